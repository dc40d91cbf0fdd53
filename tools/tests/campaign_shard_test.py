#!/usr/bin/python3
"""Unit tests of tools/campaign's shards (issue 32 item 1), without the rig:

  selection  the N shards of a campaign are disjoint, cover every run, and draw each run
             exactly as the unsharded campaign does (tools/campaign --list);
  k8s        tools/k8s/campaign-job.yaml parses as an Indexed Job, and its command run with
             each JOB_COMPLETION_INDEX selects shard INDEX+1 of SHARDS;
  parallel   GNU parallel with --sshloginfile (':', this machine) and --joblog runs the
             shards (--dry-run), a failed shard is run again by --resume-failed and only
             it, and `tools/campaign merge` of the shards equals the unsharded report;
  merge      merge refuses a run given twice, shards of another campaign, and reports a
             missing run; failures and the JUnit names (seed and moments) come through;
  ctest      (with a build dir) the campaign_shard_I_of_N tests run --shard I/N.
usage: campaign_shard_test.py [--build DIR] [TEST...]
"""
import argparse
import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

import yaml

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CAMPAIGN = os.path.join(TOP, "tools/campaign")
failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print(f"  FAIL: {what}")
    return cond


def campaign_module():
    loader = importlib.machinery.SourceFileLoader("campaign", CAMPAIGN)
    spec = importlib.util.spec_from_loader("campaign", loader)
    m = importlib.util.module_from_spec(spec)
    loader.exec_module(m)
    return m


def listed(args, env=None, shell=False):
    out = subprocess.run(args, capture_output=True, text=True, env=env, shell=shell, cwd=TOP, check=True).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def test_selection(tmp):
    for runs in (1, 7):
        whole = {r["run"]: r for r in listed([CAMPAIGN, "--runs", str(runs), "--seed", "40", "--list"])}
        expect(sorted(whole) == list(range(runs)), f"unsharded --list of {runs} runs: {sorted(whole)}")
        for n in (1, 2, 3):
            seen = []
            for i in range(1, n + 1):
                part = listed([CAMPAIGN, "--runs", str(runs), "--seed", "40", "--shard", f"{i}/{n}", "--list"])
                for r in part:
                    expect(r["run"] % n == i - 1, f"shard {i}/{n} holds run {r['run']}")
                    expect(r["params"] == whole[r["run"]]["params"] and r["events"] == whole[r["run"]]["events"],
                           f"run {r['run']} of shard {i}/{n} is drawn unlike the unsharded one")
                seen += [r["run"] for r in part]
            expect(sorted(seen) == list(range(runs)), f"{n} shards of {runs} runs cover {sorted(seen)}")
    # the same seed and N give the same runs again (nothing depends on the machine or time)
    a = listed([CAMPAIGN, "--runs", "9", "--seed", "7", "--shard", "2/3", "--list"])
    b = listed([CAMPAIGN, "--runs", "9", "--seed", "7", "--shard", "2/3", "--list"])
    expect(a == b, "the same shard listed twice differs")
    for bad in ("0/2", "3/2", "x/2", "1/0", "2"):
        r = subprocess.run([CAMPAIGN, "--shard", bad, "--list"], capture_output=True, text=True)
        expect(r.returncode == 2 and "--shard" in r.stderr, f"--shard {bad} not refused: {r.returncode} {r.stderr}")


def test_k8s(tmp):
    with open(os.path.join(TOP, "tools/k8s/campaign-job.yaml")) as f:
        job = yaml.safe_load(f)
    expect(job["apiVersion"] == "batch/v1" and job["kind"] == "Job", "not a batch/v1 Job")
    spec = job["spec"]
    expect(spec.get("completionMode") == "Indexed", "the Job is not Indexed")
    c = spec["template"]["spec"]["containers"][0]
    env = {e["name"]: e["value"] for e in c["env"]}
    shards, runs = int(env["SHARDS"]), int(env["RUNS"])
    expect(spec["completions"] == shards, f"completions {spec['completions']} != SHARDS {shards}")
    expect(spec.get("parallelism", 1) <= shards, "parallelism above the shard count")
    expect(c["command"][:2] == ["/bin/sh", "-c"], f"command {c['command']}")
    script = c["args"][0]
    seen = []
    for index in range(spec["completions"]):
        e = dict(os.environ, **env, JOB_COMPLETION_INDEX=str(index))
        e["CAMPAIGN_ARGS"] = env.get("CAMPAIGN_ARGS", "") + " --list"
        got = listed(["/bin/sh", "-c", script], env=e)
        want = listed([CAMPAIGN, "--runs", str(runs), "--seed", env["SEED"], "--shard", f"{index + 1}/{shards}",
                       "--list"])
        expect(got == want, f"JOB_COMPLETION_INDEX={index}: the pod's runs are not shard {index + 1}/{shards}'s")
        expect(all(r["shard"] == f"{index + 1}/{shards}" for r in got), f"index {index}: shard field {got[:1]}")
        seen += [r["run"] for r in got]
    expect(sorted(seen) == list(range(runs)), f"the Job's pods cover runs {sorted(set(seen))[:5]}... of {runs}")


def merged_verdicts(path):
    s = json.load(open(path))
    return {r["run"]: (r["params"], r["events"], r["ok"], r.get("dry_run", False)) for r in s["results"]}


def test_parallel(tmp):
    if not shutil.which("parallel"):
        expect(False, "GNU parallel is not installed (tools/install-deps)")
        return
    args = ["--runs", "7", "--seed", "11", "--dry-run"]
    subprocess.run([CAMPAIGN] + args + ["--out", f"{tmp}/whole"], check=True, capture_output=True)
    logins = f"{tmp}/sshlogins"
    with open(logins, "w") as f:
        f.write("2/:\n")  # ':' is GNU parallel's name for this machine; a fan-out lists user@host
    # Shard 2's folder cannot be made on the first try (its machine "fails")...
    with open(f"{tmp}/blocked", "w") as f:
        f.write("a file where shard 2's folder should go\n")
    cmd = ["parallel", "--sshloginfile", logins, "--joblog", f"{tmp}/joblog", CAMPAIGN] + args + \
        ["--shard", "{}/3", "--out", f"{tmp}/blocked-{{}}"]
    os.makedirs(f"{tmp}/blocked-1")
    os.makedirs(f"{tmp}/blocked-3")
    os.rename(f"{tmp}/blocked", f"{tmp}/blocked-2")
    r = subprocess.run(cmd + [":::", "1", "2", "3"], capture_output=True, text=True)
    expect(r.returncode == 1, f"parallel with shard 2 failing exited {r.returncode}: {r.stderr[-300:]}")
    jobs = [line.split("\t") for line in open(f"{tmp}/joblog").read().splitlines()[1:]]
    expect(sorted(int(j[6]) for j in jobs) == [0, 0, 1], f"joblog exit values {[j[6] for j in jobs]}")
    # ...and --resume-failed runs shard 2 again, only it, once its machine works.
    os.remove(f"{tmp}/blocked-2")
    r = subprocess.run(cmd[:5] + ["--resume-failed"] + cmd[5:] + [":::", "1", "2", "3"], capture_output=True,
                       text=True)
    expect(r.returncode == 0, f"parallel --resume-failed exited {r.returncode}: {r.stderr[-300:]}")
    jobs = [line.split("\t") for line in open(f"{tmp}/joblog").read().splitlines()[1:]]
    commands = [j[8] for j in jobs]
    expect(len(jobs) == 4 and sum("--shard 2/3" in c for c in commands) == 2,
           f"--resume-failed ran {commands}")
    m = subprocess.run([CAMPAIGN, "merge"] + [f"{tmp}/blocked-{i}" for i in (1, 2, 3)] + ["--out", f"{tmp}/merged"],
                       capture_output=True, text=True)
    expect(m.returncode == 0, f"merge exited {m.returncode}: {m.stdout[-300:]}")
    expect(merged_verdicts(f"{tmp}/merged/campaign.json") == merged_verdicts(f"{tmp}/whole/campaign.json"),
           "the merged report differs from the unsharded one")
    for i in range(7):
        expect(os.path.exists(f"{tmp}/blocked-{i % 3 + 1}/run-{i:03d}/junit.xml"), f"run {i} has no junit.xml")


def fake_results(m, seed, runs, shard, shards, fail=()):
    kinds = {"faults", "kills"}
    res = []
    for i in m.shard_runs(runs, shard, shards):
        p = m.draw_run(seed + i, kinds)
        ok = i not in fail
        res.append({"run": i, "params": p, "events": m.demo_args(p, "", True, False)[1], "demo_exit": 0 if ok else 1,
                    "wall_s": 30.0, "frames": 500, "ok": ok,
                    "problems": [] if ok else ["the robot is not on the goal"], "dir": f"run-{i:03d}"})
    campaign = {"seed": seed, "runs": runs, "kinds": sorted(kinds), "auth": True, "shard": shard, "shards": shards,
                "indices": m.shard_runs(runs, shard, shards)}
    return m.summarise(campaign, res)


def test_merge(tmp):
    m = campaign_module()
    for i in (1, 2):
        os.makedirs(f"{tmp}/s{i}")
        m.write_report(f"{tmp}/s{i}", fake_results(m, 5, 5, i, 2, fail={3}), f"shard-{i}")
    r = subprocess.run([CAMPAIGN, "merge", f"{tmp}/s1", f"{tmp}/s2", "--out", f"{tmp}/m"], capture_output=True,
                       text=True)
    expect(r.returncode == 1, f"merge of a campaign with a failed run exited {r.returncode}")
    s = json.load(open(f"{tmp}/m/campaign.json"))
    expect((s["runs"], s["passed"], s["failed"], s["missing"]) == (5, 4, 1, []),
           f"merged counts {s['runs'], s['passed'], s['failed'], s['missing']}")
    expect([x["run"] for x in s["results"]] == [0, 1, 2, 3, 4], "merged runs not in order")
    suite = ET.parse(f"{tmp}/m/junit.xml").getroot().find("testsuite")
    cases = suite.findall("testcase")
    expect(suite.get("tests") == "5" and suite.get("failures") == "1", f"junit counts {suite.attrib}")
    p3 = m.draw_run(8, {"faults", "kills"})
    name3 = cases[3].get("name")
    expect(f"seed 8" in name3 and f"sim={p3['kill_at_s']}s" in name3 and f"sim={p3['partition_at_s']}s" in name3,
           f"run 3's JUnit name lacks its seed or moments: {name3}")
    expect(cases[3].find("failure") is not None and cases[0].find("failure") is None, "failure elements")
    r = subprocess.run([CAMPAIGN, "merge", f"{tmp}/s1"], capture_output=True, text=True)
    expect(r.returncode == 1 and "missing (runs [1, 3])" in r.stdout, f"a missing shard: {r.stdout[-200:]}")
    r = subprocess.run([CAMPAIGN, "merge", f"{tmp}/s1", f"{tmp}/s1"], capture_output=True, text=True)
    expect(r.returncode == 2 and "twice" in r.stderr, f"a shard given twice: {r.stderr}")
    os.makedirs(f"{tmp}/other")
    m.write_report(f"{tmp}/other", fake_results(m, 6, 5, 2, 2), "other")
    r = subprocess.run([CAMPAIGN, "merge", f"{tmp}/s1", f"{tmp}/other"], capture_output=True, text=True)
    expect(r.returncode == 2 and "another campaign" in r.stderr, f"shards of two campaigns: {r.stderr}")


def test_ctest(tmp, build):
    if not build:
        print("  (no --build: skipped)")
        return
    r = subprocess.run(["ctest", "--test-dir", build, "--show-only=json-v1", "-L", "^campaign"], capture_output=True,
                       text=True, check=True)
    tests = json.loads(r.stdout)["tests"]
    expect(tests, "no campaign_shard_I_of_N test")
    n = len(tests)
    for t in tests:
        cmd = t["command"]
        shard = cmd[cmd.index("--shard") + 1]
        i = int(shard.split("/")[0])
        expect(t["name"] == f"campaign_shard_{i}_of_{n}" and shard == f"{i}/{n}", f"{t['name']} runs --shard {shard}")
        labels = next(p["value"] for p in t["properties"] if p["name"] == "LABELS")
        expect(f"campaign_shard_{i}" in labels and "unit" not in labels and "can" not in labels,
               f"{t['name']} labels {labels}")
    expect(sorted(int(t["name"].split("_")[2]) for t in tests) == list(range(1, n + 1)), "shard tests 1..N")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", help="build dir: also check the CTest shard tests")
    ap.add_argument("tests", nargs="*")
    a = ap.parse_args()
    tests = {"selection": test_selection, "k8s": test_k8s, "parallel": test_parallel, "merge": test_merge,
             "ctest": lambda tmp: test_ctest(tmp, a.build)}
    for name in a.tests or tests:
        print(f"campaign_shard_test: {name}")
        with tempfile.TemporaryDirectory() as tmp:
            tests[name](tmp)
    print(f"campaign_shard_test: {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
