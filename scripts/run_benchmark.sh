#!/usr/bin/env bash
# The committed benchmark (docs/benchmark.md): every suite under ideal actuation, the
# joint-mode headline rows and the waveform LOS rows under the thesis's motors, each run's
# per-episode records in docs/data/benchmark/ (the input of `flagellum report`), logs in
# runs/bench/. A suite whose records exist is skipped, so an interrupted run resumes.
#
#   nohup scripts/run_benchmark.sh [NAME ...] > runs/bench.log 2>&1 &   (NAMEs: only those runs)
#   .venv/bin/flagellum report docs/data/benchmark --page docs/benchmark.md
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
flagellum=${FLAGELLUM:-$root/.venv/bin/flagellum}
data=$root/docs/data/benchmark
logs=$root/runs/bench
mkdir -p "$data" "$logs"

only=("$@")

run() {  # NAME ARGS...
    local name=$1
    shift
    if ((${#only[@]})) && [[ " ${only[*]} " != *" $name "* ]]; then
        return 0
    fi
    if [[ -f $data/$name.json ]]; then
        echo "$(date -u +%H:%M:%S) skip $name (records exist)"
        return 0
    fi
    echo "$(date -u +%H:%M:%S) start $name"
    if "$flagellum" benchmark "$@" --no-progress --tracks 0 --records "$data/$name.json.part" \
        > "$logs/$name.log" 2>&1; then
        mv "$data/$name.json.part" "$data/$name.json"
        echo "$(date -u +%H:%M:%S) done  $name"
    else
        echo "$(date -u +%H:%M:%S) FAIL  $name (see $logs/$name.log)"
    fi
}

# sharp_ideal, vessel-upstream-hard_ideal: the groups of issue 20; the energy-trained groups
# of issue 21 are their own runs (*_energy, learned rows only: the LOS rows are *_ideal's), so
# a re-run does not record one row twice (flagellum report refuses that).
run sharp_ideal --suite sharp --groups ppo-sharp-heading,ppo-sharp-joint,ppo-sharp-waveform
run vessel-upstream-hard_ideal --suite vessel-upstream-hard --groups ppo-uphard-joint,ppo-uphard-waveform
for suite in still current vessel vessel-upstream carotid; do
    run "${suite}_ideal" --suite "$suite"
done
run sharp_energy --suite sharp --no-baselines \
    --groups ppo-sharp-joint-energy-w1,ppo-sharp-joint-energy-w3,ppo-sharp-joint-energy-w5,ppo-sharp-joint-energy-w10
run vessel-upstream-hard_energy --suite vessel-upstream-hard --no-baselines \
    --groups ppo-uphard-waveform-energy-w1,ppo-uphard-waveform-energy-w3
run vessel-upstream-hard_energy_joint --suite vessel-upstream-hard --no-baselines \
    --groups ppo-uphard-joint-energy-w1
run sharp_motor --suite sharp --modes waveform --groups ppo-sharp-joint --actuation motor
run vessel-upstream-hard_motor --suite vessel-upstream-hard --modes waveform \
    --groups ppo-uphard-joint --actuation motor
run upstream-frontier_ideal --suite upstream-frontier
echo "$(date -u +%H:%M:%S) benchmark finished"
