# End-to-end tests (label can): both hosts and the robot as separate processes on a vxcan
# pair between two network namespaces, driven by tools/demo, checked by check_run.py
# against the simulator's truth log, the planner's trace and the decoded candump log.
# rig_add_scenario(NAME DEMO args... CHECK args...)
# LABEL: can (default), controllers (the SJA1000 controllers of tools/canvm --controllers 2)
# or mcu (the control host as firmware in qemu-system-arm, tools/demo --control-host mcu;
# its image is built by the unit test mcu_image_build).
# MCAP: also read the run's run.mcap with @mcap/core against its candump.log (issue 31;
# scenario.sh), on two scenarios only: the recording is the same code on every run.
function(rig_add_scenario name)
  cmake_parse_arguments(S "MCAP" "LABEL" "DEMO;CHECK" ${ARGN})
  if(NOT S_LABEL)
    set(S_LABEL can)
  endif()
  add_test(NAME e2e_${name}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scenario.sh ${CMAKE_BINARY_DIR}/e2e/${name}
            -- ${S_DEMO} -- ${S_CHECK})
  set(check_mcap 0)
  if(S_MCAP)
    set(check_mcap 1)
  endif()
  set(timeout 1200)
  if(S_LABEL STREQUAL "mcu")
    set(timeout 2400)  # a firmware run under nested emulation: about 15 minutes
  endif()
  set_tests_properties(e2e_${name} PROPERTIES LABELS ${S_LABEL} TIMEOUT ${timeout}
    ENVIRONMENT "RIG_BUILD_DIR=${CMAKE_BINARY_DIR};RIG_CHECK_MCAP=${check_mcap}")
endfunction()

set(ETL ${PROJECT_SOURCE_DIR}/maps/etl1975.map)

# PAPER.md §3.1: (7,9) impassable, unknown to the planner: the 3rd command fails, the
# planner estimates S(?,9,E), records (7,9) and re-plans; exactly one failure, one re-plan.
# On CAN FD (tools/demo --fd, link/PROTOCOL.md §15: both hosts --fd, the vxcan pair at MTU
# 72; every other scenario runs on classic CAN, the default): every frame on the cable is a
# CAN FD frame and candecode reads them all. No fault, but not --no-retransmissions: in
# the loaded VM either host at times does not read its socket for 30-490 ms (both share two
# TCG vCPUs with the simulation running at ~10x real time, on a machine at load 5-8),
# longer than any RTO that still recovers fast under loss, so the control host
# retransmits (9, 13, 12, 5 frames in four runs; PROTOCOL.md §12.4). What holds on any
# machine, and is checked (--retransmissions-harmless): every repeat reached the other end
# and was dropped there as a duplicate.
rig_add_scenario(section31 MCAP
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --fd
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9
        --fd --retransmissions-harmless)

# The same with 20% loss, 5% duplication, delay with jitter and 1% corruption on both
# directions, and a 3-second partition as the robot drives back west through (4,9) after
# the turn-around; the planning host starts first this time. The link is authenticated
# (a fresh key, link/PROTOCOL.md §11): every frame is followed by its MAC frame, which
# the faults lose, duplicate and separate from it as well. tools/check then decodes this
# run's candump log with the Wireshark dissector (tshark) and the DBC (canmatrix), natively,
# each held to candecode frame by frame (issue 12; tools/wireshark/README.md).
# Every --at below is keyed to the simulation (the robot's position), applied by the robot
# process in lockstep: the same moment on a fast, a slow or a loaded machine.
rig_add_scenario(section31_faults
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --planner-first
       --fault "loss 20% duplicate 5% delay 3ms 2ms corrupt 1%" --at enter=4,9*2:partition:3 --auth
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9
        --event enter=4,9*2:hold:partition:3 --auth)

# SIGKILL of the planning host as the robot drives south through (3,11) after the
# re-plan; it resumes from its journal. No action runs twice or is skipped (truth log).
# The planner asks the operator (--ask-operator): the estimate S(?,9,E) x in [5,7] after
# the failure is wider than one cell. It waits (nothing handed out) until the operator
# answers 5,9,E (not its own best guess, 6,9,E): it re-plans from S(5,9,E) and records
# (6,9), the cell ahead of where the operator put the robot. The restarted planning host
# replays the question and the answer from its journal and ends as the operator said.
rig_add_scenario(kill_planner
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --at enter=3,11:kill-planner
       --ask-operator --at question=1:operator:answer:1:5,9,E
  CHECK --goal 15,9,E --failures 1 --planner-restarts 1 --history-cell 6,9
        --event enter=3,11:hold:kill-planner --answered 1:5,9,E --operator "answer 1 5,9,E")

# SIGKILL of the control host in the middle of the go-ahead from (3,9) to (3,15), as the
# robot enters (3,12); it resumes from its core memory, reports the action it was running
# as interrupted, and the planner re-plans from its estimate. The truth log shows every
# action started and ended once.
rig_add_scenario(kill_control
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --at enter=3,12:kill-control
  CHECK --goal 15,9,E --min-failures 1 --control-restarts 1 --history-cell 7,9
        --event enter=3,12:hold:kill-control)

# A route blocked while the robot is already driving towards it: the obstacle appears on
# (8,9) in the physics step where the robot, on the go-ahead from (3,9) towards (9,9),
# enters (4,9) — applied by the simulator itself, so it lands there on any machine.
rig_add_scenario(block_while_driving
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block none --at enter=4,9:block:8,9
  CHECK --goal 15,9,E --failures 1 --replans 1 --history-cell 8,9
        --event enter=4,9:block:8,9)

# A generated map larger than Fig. 3 (21 x 21 cells, tools/genmap --blocks 4 --spacing 5
# --missing 0.12 --seed 7) with three blockages the planner does not know of.
rig_add_scenario(generated_map
  DEMO --map ${PROJECT_SOURCE_DIR}/maps/grid4x5_seed7.map --from 0,0,E --to 20,15,N
       --block 13,0 --block 15,7 --block 17,15
  CHECK --goal 20,15,N --min-failures 2)

# A hostile node at each end of the cable floods the bus with 4000 frames/s in all, about
# what a saturated 500 kbit/s bus carries in 8-byte frames (noise,
# bad CRCs, wrong lengths, bad fields, stale session tags, replays of live frames) for the
# whole §3.1 run: both hosts stay up, count and drop what reaches them by kind, and the
# run ends as without the flood, every action once. (The candump log drops frames under the
# flood, so the failure count is taken from the planner's trace, not from the log.)
rig_add_scenario(flood
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --flood 4000
  CHECK --goal 15,9,E --min-failures 1 --replans 1 --history-cell 7,9 --true-blocks 7,9
        --planner-restarts 0 --control-restarts 0 --flood)
# The flooders hear a small share of the live traffic (the kernel drops most frames under
# the flood); what they do not hear in time they make with the rig's codec (canflood.cpp).

# Issue 26: a hostile node answers every genuine Auth frame with a forged one (the same id
# and byte 0, a made-up MAC) for the whole authenticated §3.1 run (tools/canforge). Before,
# the forgery waited for the next frame of its kind and low bits, was checked against it,
# failed, and took the genuine frame with it: every heartbeat was lost and the link never
# came up. Now a failed check takes nothing (link/PROTOCOL.md §11.3): the link comes up, the
# run ends as without the forger, and the hosts count every forgery.
rig_add_scenario(forged_auth
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --auth --forge-auth
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9
        --auth --forged-auth --planner-restarts 0 --control-restarts 0)

# On two real CAN controller drivers (label controllers; tools/canvm --controllers 2: SJA1000
# boards on one emulated bus at 500 kbit/s, bus time emulated, transmit queue 10): §3.1 as
# above, and §3.1 with the faults of section31_faults plus the planner's controller taken
# down for 3 s as the robot drives back west through (4,9) after the turn-around (a cable
# pulled and plugged back in) instead of the netem partition. Checked against the truth
# like the others; the report must show both controllers ERROR-ACTIVE at the end.
rig_add_scenario(controllers_section31
  LABEL controllers
  DEMO --bus controllers --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9
        --controllers)
rig_add_scenario(controllers_section31_faults
  LABEL controllers
  DEMO --bus controllers --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9 --planner-first
       --fault "loss 20% duplicate 5% delay 3ms 2ms corrupt 1%" --at enter=4,9*2:unplug:3
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9
        --event enter=4,9*2:hold:unplug:3 --controllers --cable-pulled)

# The control host as firmware (issue 27, label mcu; run in the VM's boot after the
# controllers lane): the Cortex-M3 image in qemu-system-arm -M lm3s6965evb, on the bus
# through slcand, the kernel's slcan driver and can-gw, its robot over UART2. §3.1 as the
# Linux control host runs it; then §3.1 under the faults of section31_faults (but
# unauthenticated: the firmware has no link key yet) with a SIGKILL of the emulator (the
# board's power cut) as the robot enters (3,12): the image boots again, resumes from the
# core memory it keeps in the robot port's battery-backed RAM, reports the interrupted
# action, and every action still starts and ends once in the truth log. One run for the
# fault mix and the kill: under nested emulation a firmware run takes minutes
# (control_host/board/lm3s6965evb/README.md, "Speed").
rig_add_scenario(mcu_section31
  LABEL mcu
  DEMO --control-host mcu --timeout 2100 --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9
  CHECK --goal 15,9,E --failures 1 --replans 1 --failure-then-replan --history-cell 7,9)
rig_add_scenario(mcu_faults_kill
  LABEL mcu
  DEMO --control-host mcu --timeout 2100 --map ${ETL} --from 3,3,S --to 15,9,E --block 7,9
       --fault "loss 20% duplicate 5% delay 3ms 2ms corrupt 1%" --at enter=3,12:kill-control
  CHECK --goal 15,9,E --min-failures 1 --control-restarts 1 --history-cell 7,9
        --event enter=3,12:hold:kill-control)

# A small sample of the fault campaign (tools/campaign): three runs of §3.1 with seeded
# random faults (loss, duplication, delay with jitter, 1% corruption, a partition) and a
# SIGKILL of either host at a seeded moment of the simulation, each checked against the
# simulator's truth, on an authenticated link (a restarted host takes a new epoch from its
# key's counter). Two at a time (--jobs 2: each run in namespaces of its own, both vCPUs
# busy). The long campaigns are run by hand (tools/campaign --runs 50).
add_test(NAME e2e_campaign_sample
  COMMAND ${PROJECT_SOURCE_DIR}/tools/campaign --inside --runs 3 --seed 1 --auth --jobs 2
          --out ${CMAKE_BINARY_DIR}/e2e/campaign_sample --timeout 600)
set_tests_properties(e2e_campaign_sample PROPERTIES LABELS can TIMEOUT 1800
  ENVIRONMENT "RIG_BUILD_DIR=${CMAKE_BINARY_DIR}" FIXTURES_SETUP campaign_sample)

# Issue 32 item 1: the same three runs as two shards under GNU parallel (two jobs at once,
# each shard in namespaces of its own, through parallel's --sshloginfile with the local
# machine ':' and its --joblog), merged with `tools/campaign merge`; the merged report must
# hold the same runs with the same faults, events and verdicts as e2e_campaign_sample's
# unsharded one (tests/e2e/campaign_shards.sh).
add_test(NAME e2e_campaign_shards
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign_shards.sh ${CMAKE_BINARY_DIR}/e2e/campaign_shards
          ${CMAKE_BINARY_DIR}/e2e/campaign_sample --runs 3 --seed 1 --auth --timeout 600)
set_tests_properties(e2e_campaign_shards PROPERTIES LABELS can TIMEOUT 1800
  ENVIRONMENT "RIG_BUILD_DIR=${CMAKE_BINARY_DIR}" FIXTURES_REQUIRED campaign_sample)

# The campaign fanned out with CTest (tools/README.md): RIG_CAMPAIGN_SHARDS tests
# campaign_shard_I_of_N, each `tools/campaign --shard I/N` of one seeded campaign, labels
# `campaign` and `campaign_shard_I` (no lane runs them: tools/check runs unit, can and
# controllers). On machine I: `ctest -L campaign_shard_I` (or `ctest -I I,I -L campaign`);
# on one machine: `ctest -L campaign -j N`; then `tools/campaign merge build/campaign/shard-*`.
set(RIG_CAMPAIGN_SHARDS 2 CACHE STRING "shards of the CTest-driven campaign (tests campaign_shard_I_of_N)")
set(RIG_CAMPAIGN_RUNS 10 CACHE STRING "runs of the CTest-driven campaign")
set(RIG_CAMPAIGN_SEED 1 CACHE STRING "seed of the CTest-driven campaign")
set(RIG_CAMPAIGN_ARGS "" CACHE STRING "more tools/campaign options for it (a ;-list, e.g. --auth;--jobs;2)")
foreach(i RANGE 1 ${RIG_CAMPAIGN_SHARDS})
  add_test(NAME campaign_shard_${i}_of_${RIG_CAMPAIGN_SHARDS}
    COMMAND ${PROJECT_SOURCE_DIR}/tools/campaign --no-build --shard ${i}/${RIG_CAMPAIGN_SHARDS}
            --runs ${RIG_CAMPAIGN_RUNS} --seed ${RIG_CAMPAIGN_SEED}
            --out ${CMAKE_BINARY_DIR}/campaign/shard-${i} ${RIG_CAMPAIGN_ARGS})
  set_tests_properties(campaign_shard_${i}_of_${RIG_CAMPAIGN_SHARDS} PROPERTIES
    LABELS "campaign;campaign_shard_${i}" ENVIRONMENT "RIG_BUILD_DIR=${CMAKE_BINARY_DIR}")
endforeach()

# The operator console, live (issue 10), one run for several checks, each operator command
# keyed to the robot's true position (the robot holds the simulation while tools/demo runs
# `tools/operator CMD` and waits for the planner's answer). No obstacle in the world. On
# the first go-ahead, from (3,3) south to (3,9):
#  - entering (3,5): `pause`;
#  - entering (3,6): `block 9,9` in the PLANNER's model: the handed actions are retracted
#    (Cancel on the wire, none before), the control host confirms and asks for more, and
#    gets no ActionAssign until
#  - entering (3,8): `resume`; the new route goes round (9,9), which the robot never enters;
#  - entering (7,15): `goal 3,15,N`, off the planned route (it needs a turn-around): the
#    queued go-ahead on to (15,15) is cancelled and the new goal is reached;
#  - interactive (tools/demo --interactive, here in lockstep): at that goal the rig stays
#    up and waits; the operator's next goal, `goal 3,9,N`, is reached; then `quit`.
rig_add_scenario(operator_console
  DEMO --map ${ETL} --from 3,3,S --to 15,9,E --block none --interactive --time-scale 0
       --at enter=3,5:operator:pause --at enter=3,6:operator:block:9,9
       --at enter=3,8:operator:resume --at enter=7,15:operator:goal:3,15,N
       --at goal=1:operator:goal:3,9,N --at goal=2:operator:quit
  CHECK --goal 3,9,N --failures 0 --history-cell 9,9 --never-enters 9,9 --never-enters 11,15
        --replan-note "an operator instruction changed the model"
        --operator "block 9,9" --operator pause --operator resume --operator "goal 3,15,N"
        --operator "goal 3,9,N" --operator quit --goals-reached 2
        --cancel-after-operator "block 9,9" --no-assign-while-paused)

# Issue 11: PAPER.md §3.2 learned on the rig. Every primitive is a LearnAssign / LearnReport
# over the cable with 10% loss and 5% duplication on both directions, performed by the arm
# process (firmware_sim's arm, the true world of paper-blocks.pddl). The control host is
# SIGKILLed after the arm performed primitive 12 and before its answer went out (the arm
# holds it: keyed to the protocol, not the clock), then the planning host likewise at 25;
# each restarts from its journal. check_learn.py: the arm's own log holds 1..N each once
# (it never acted twice), the trace equals the golden in-process trace byte for byte, and
# the learned rules equal the in-process run's. One run: the learning itself took 22 s in the VM
# (64 s with the machine at load 8, where the whole test took 187 s).
rig_add_scenario(learn_on_rig
  DEMO --learn --fault "loss 10% duplicate 5%" --at primitive=12:kill-control --at primitive=25:kill-planner
  CHECK --kill-control-at 12 --kill-planner-at 25)

# Several robots on one bus (issue 13): three robots whose lone routes cross on the paper's
# map (a east then south, b west then south, c north through both), one planning host
# (planning_host fleet-serve) and three control hosts (nodes 1..3) on the one vxcan pair
# with 20% loss both ways, one robot process with every body. Robot c's control host is
# SIGKILLed as c enters (9,12), in the middle of its go-ahead north from (9,15): the robot
# process freezes every body's clock there (FleetLockstep's hold), tools/demo kills and
# restarts that control host, which resumes from its core memory and reports the action
# interrupted; the planner's FleetServer takes it as c's failure and re-plans c. Several
# checks in one run (check_fleet.py): every body ends on its goal by its truth log (c
# included: it resumed), every action started and ended once per robot on its truth log,
# fleet_truth finds no two bodies ever closer than one body length, the hold fired once
# with c's body on (9,12), c's control host resumed once from core memory and the planner
# saw it restart, the loss made the sessions retransmit, and at least one robot's step
# waited for another robot to leave its cells. The fleet is authenticated (--auth: one
# fresh key for every host, link/PROTOCOL.md §11.4 and §14): check_fleet --auth checks
# that every host said so, every robot's session verified MACs (c's after its restart
# too, under its new epoch) and the Auth frames on the wire check out with the key.
rig_add_scenario(fleet3_loss MCAP
  DEMO --map ${ETL} --robot a:3,3,E:15,15 --robot b:15,3,W:3,15 --robot c:9,15,N:9,3 --block none
       --fault "loss 20%" --at enter=9,12:kill-control:c --timeout 900 --auth
  CHECK --robot a:15,15 --robot b:3,15 --robot c:9,3 --min-retransmissions 1 --min-waits 1 --kill c:9,12 --auth)

# Five robots on a generated map (21 x 21 cells, maps/grid4x5_seed7.map), their starts and
# goals drawn by the fleet planner with seed 21 (tools/demo --robots 5: r1 (5,0) -> (15,15),
# r2 (0,10) -> (15,5), r3 (10,5) -> (15,20), r4 (20,20) -> (20,15), r5 (0,5) -> (10,10); the
# routes of r1, r2, r3 and r5 share cells). check_fleet reads the drawn tasks from the run's
# fleet-tasks.txt and checks every body on its goal by its truth log, every action once, no
# two bodies closer than one body length, and that steps waited for other robots.
rig_add_scenario(fleet5_generated
  DEMO --map ${PROJECT_SOURCE_DIR}/maps/grid4x5_seed7.map --robots 5 --seed 21 --block none
  CHECK --min-waits 1)

# A robot that leaves and comes back (issue 13 item 1): robot b drives north from (9,15)
# through (9,9) to (9,3), robot a south from (3,3) and east along y = 9 through (9,9) to
# (15,9); b is planned first, so a's way east waits for b's leg to end. As b enters (9,12),
# in the middle of that leg, its control host is SIGKILLed for good (--at
# enter=9,12:leave-control:b). b's step never ends, so a waits for it whatever the
# machine's speed, until the planning host has had b's link down for 5 s (--leave-after 5)
# and takes b to have left: a is planned around b's body, on every cell of b's leg (back
# north, along y = 3, down x = 15). As a enters (6,3) on that detour, b's control host
# starts again from its core memory (--at a/enter=6,3:join-control:b): it reports the
# action interrupted, b goes back to where its leg set out, the fleet is planned again
# with b, and both reach their goals. check_fleet --leave: b's body stood on (9,12) at the
# kill, came to rest and stood until the join, the planner took b to have left, planned
# around it and had it back.
rig_add_scenario(fleet_leave_join
  DEMO --map ${ETL} --robot b:9,15,N:9,3 --robot a:3,3,S:15,9 --block none --leave-after 5
       --at enter=9,12:leave-control:b --at a/enter=6,3:join-control:b
  CHECK --robot b:9,3 --robot a:15,9 --leave b:9,12)
