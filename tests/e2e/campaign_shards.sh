#!/usr/bin/env bash
# campaign_shards.sh OUT UNSHARDED_DIR CAMPAIGN_ARGS...
# Issue 32 item 1, on the rig (label can: where SocketCAN exists, inside tools/canvm here):
# the campaign of CAMPAIGN_ARGS as two shards under GNU parallel, both at once (each run in
# namespaces of its own, tools/campaign), driven the way a fan-out over machines is: an
# --sshloginfile (here the one line "2/:", GNU parallel's name for this machine, two jobs)
# and a --joblog. `tools/campaign merge` joins the shards; the merged report must hold the
# same runs, with the same faults, events and verdicts, as the unsharded campaign.json in
# UNSHARDED_DIR (e2e_campaign_sample's, the same CAMPAIGN_ARGS).
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
top="$(cd "$here/../.." && pwd)"
out="$1"; ref="$2"; shift 2
command -v parallel >/dev/null || { echo "campaign_shards: no GNU parallel (tools/install-deps installs it)"; exit 1; }
[ -f "$ref/campaign.json" ] || { echo "campaign_shards: no unsharded report $ref/campaign.json"; exit 1; }
rm -rf "$out"; mkdir -p "$out"
echo "2/:" > "$out/sshlogins"
parallel --sshloginfile "$out/sshlogins" --joblog "$out/joblog" --tag --line-buffer \
  "$top/tools/campaign" --inside --shard {}/2 "$@" --out "$out/shard-{}" ::: 1 2
prc=$?
echo "campaign_shards: GNU parallel exited $prc; joblog:"; cat "$out/joblog"
"$top/tools/campaign" merge "$out/shard-1" "$out/shard-2" --out "$out/merged"
mrc=$?
/usr/bin/python3 - "$ref/campaign.json" "$out/merged/campaign.json" "$out/joblog" <<'PY'
import json, sys
ref, merged = (json.load(open(p)) for p in sys.argv[1:3])
def verdicts(s):
    return {r["run"]: (r["params"], r["events"], r["ok"]) for r in s["results"]}
problems = []
a, b = verdicts(ref), verdicts(merged)
if set(a) != set(b):
    problems.append(f"runs differ: unsharded {sorted(a)}, merged {sorted(b)}")
for i in sorted(set(a) & set(b)):
    if a[i] != b[i]:
        problems.append(f"run {i} differs: unsharded {a[i]}, merged {b[i]}")
for k in ("runs", "passed", "failed", "kill_moments", "fault_mixes"):
    if ref[k] != merged[k]:
        problems.append(f"{k}: unsharded {ref[k]}, merged {merged[k]}")
jobs = [l.split("\t") for l in open(sys.argv[3]).read().splitlines()[1:]]
if len(jobs) != 2:
    problems.append(f"the joblog has {len(jobs)} jobs, not 2")
for p in problems:
    print(f"campaign_shards: {p}")
if problems:
    sys.exit(1)
print(f"campaign_shards: merged report of 2 shards equals the unsharded one: {merged['runs']} runs, "
      f"{merged['passed']} passed, {merged['failed']} failed")
PY
crc=$?
[ "$prc" = 0 ] && [ "$mrc" = 0 ] && [ "$crc" = 0 ]
