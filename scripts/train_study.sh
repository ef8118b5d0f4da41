#!/usr/bin/env bash
# Train a study: every "CONFIG SEED [TIMESTEPS]" line of a plan file (configs/agents/
# relative names), P runs at a time, each pinned to one core (CORE_OFFSET shifts the
# cores, for two studies side by side) with one torch and one
# rayon thread, in the background-friendly way: one directory per run under OUT
# (runs/study by default) with its train.log, checkpoints, TensorBoard logs and the
# resolved config; a run whose model.zip exists is skipped, so re-running the script
# after an interrupted session resumes the plan.
#
#   scripts/train_study.sh PLAN [P] [OUT]
#   nohup scripts/train_study.sh docs/data/study_plan.txt 2 > runs/study.log 2>&1 &
set -euo pipefail
plan=${1:?usage: train_study.sh PLAN [P] [OUT]}
parallel=${2:-2}
out=${3:-runs/study}
root=$(cd "$(dirname "$0")/.." && pwd)
flagellum=${FLAGELLUM:-$root/.venv/bin/flagellum}
mkdir -p "$out"
ncores=$(nproc)

run_one() {
    local slot=$1 cfg=$2 seed=$3 steps=${4:-}
    local name dir
    name=$(basename "$cfg" .toml)_s$seed
    dir=$out/$name
    if [[ -f $dir/model.zip ]]; then
        echo "$(date -u +%H:%M:%S) skip $name (done)"
        return 0
    fi
    local extra=()
    [[ -n $steps ]] && extra=(--timesteps "$steps")
    echo "$(date -u +%H:%M:%S) start $name on core $(((slot + ${CORE_OFFSET:-0}) % ncores))"
    mkdir -p "$dir"
    if OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 RAYON_NUM_THREADS=1 \
        taskset -c $(((slot + ${CORE_OFFSET:-0}) % ncores)) "$flagellum" train "$root/configs/agents/$cfg" \
        --seed "$seed" --out "$dir" --no-progress --verbose 0 "${extra[@]}" \
        > "$dir/train.log" 2>&1; then
        echo "$(date -u +%H:%M:%S) done  $name: $(tail -n 1 "$dir/train.log")"
    else
        echo "$(date -u +%H:%M:%S) FAIL  $name (see $dir/train.log)"
    fi
}

# One worker per slot, each taking every P-th line of the plan (comments and blanks skipped).
mapfile -t lines < <(grep -v '^\s*\(#\|$\)' "$plan")
for ((slot = 0; slot < parallel; slot++)); do
    (
        for ((i = slot; i < ${#lines[@]}; i += parallel)); do
            # shellcheck disable=SC2086
            run_one "$slot" ${lines[$i]}
        done
    ) &
done
wait
echo "$(date -u +%H:%M:%S) study finished"
