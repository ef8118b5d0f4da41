#!/usr/bin/env bash
# A real Ray cluster on this machine, loopback only: a head node and NODES-1 worker nodes,
# each started with `ray start`, then COMMAND as the driver, connecting by address
# (RAY_ADDRESS=127.0.0.1:6379 is exported for it). Everything runs in a network namespace
# of its own with only loopback up (and a PID namespace, so no Ray process outlives it):
# inside, Ray binds 127.0.0.1 and reaches nothing else. Needs root (unshare).
#
#   scripts/ray_local_cluster.sh NODES CPUS_PER_NODE COMMAND [ARGS...]
#   scripts/ray_local_cluster.sh 2 1 .venv-rllib/bin/python -m flagellum.rllib train ...
#
# RAY (default: the `ray` next to the python of COMMAND, else on PATH) is the Ray CLI.
# On a real cluster none of this is needed: start the head and the workers with
# `ray start` on their machines and give the driver `--address HEAD_IP:6379`.
set -euo pipefail

if [ "$#" -lt 3 ]; then
	echo "usage: $0 NODES CPUS_PER_NODE COMMAND [ARGS...]" >&2
	exit 2
fi

if [ -z "${FLAGELLUM_RAY_NETNS:-}" ]; then
	# Re-enter in fresh network + PID namespaces (with their own /proc, which Ray reads);
	# --kill-child ends the namespace, and every Ray process in it, with us.
	exec unshare --net --pid --fork --mount-proc --kill-child env FLAGELLUM_RAY_NETNS=1 bash "$0" "$@"
fi

nodes=$1
cpus=$2
shift 2
ip link set lo up

if [ -z "${RAY:-}" ]; then
	py_dir=$(dirname "$(command -v "$1")")
	if [ -x "$py_dir/ray" ]; then RAY="$py_dir/ray"; else RAY=ray; fi
fi

# Ray's session files (sockets, logs) go to a fresh short directory, removed at the end;
# the auth token (Ray 2.61 requires one) to a HOME of its own, so nothing is shared with
# other Ray users of the machine.
tmp=$(mktemp -d /tmp/rayXXXXXX)
export HOME="$tmp/home"
mkdir -p "$HOME"
export RAY_ADDRESS=127.0.0.1:6379
export RAY_USAGE_STATS_ENABLED=0
# Ray starts its workers (the env runners, which do the sampling) at nice 15 by default, so
# any other work on the machine starves them (measured: sampling 4x slower beside two niced
# builds); a training cluster's workers compete as equals: nice 0, unless set already.
export RAY_worker_niceness="${RAY_worker_niceness:-0}"
pids=()
cleanup() {
	for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
	for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
	rm -rf "$tmp"
}
trap cleanup EXIT

if "$RAY" get-auth-token --help >/dev/null 2>&1; then
	"$RAY" get-auth-token --generate >/dev/null 2>&1
fi

"$RAY" start --head --node-ip-address 127.0.0.1 --port 6379 --num-cpus "$cpus" \
	--num-gpus 0 --include-dashboard false --temp-dir "$tmp/ray" --block \
	>"$tmp/head.log" 2>&1 &
pids+=($!)

# Wait (bounded) until the head answers, then add the workers and wait for all of them.
wait_nodes() {
	local want=$1 i
	for i in $(seq 1 120); do
		# `ray status` lists the alive nodes under "Active:", one "node_<id>" line each.
		if [ "$("$RAY" status --address "$RAY_ADDRESS" 2>/dev/null |
			sed -n '/^Active:/,/^Pending:/p' | grep -c 'node_')" -ge "$want" ]; then
			return 0
		fi
		sleep 1
	done
	echo "ray_local_cluster: $want node(s) not alive after 120 s" >&2
	cat "$tmp"/*.log >&2 || true
	return 1
}
wait_nodes 1
for k in $(seq 2 "$nodes"); do
	"$RAY" start --address "$RAY_ADDRESS" --node-ip-address 127.0.0.1 --num-cpus "$cpus" \
		--num-gpus 0 --block >"$tmp/worker$k.log" 2>&1 &
	pids+=($!)
done
wait_nodes "$nodes"
echo "ray_local_cluster: $nodes node(s) x $cpus CPU(s) at $RAY_ADDRESS (loopback only)" >&2

"$@"
