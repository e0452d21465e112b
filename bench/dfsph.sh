#!/usr/bin/env bash
# The DFSPH scene beside SPlisHSPlasH, back to back (docs/performance.md, "Streaming the
# solver's table"): for each round, at 7 936 particles and at 31 250, to
# the same simulated time,
#   - the shipped scenes/dam_break_3d_dfsph.ron (the measured feedback, the CFL step, the
#     stored lists without a skin);
#   - the shipped scene with the default neighbours (`neighbors: Auto`: a 20% skin);
#   - the shipped scene with Chebyshev acceleration (`chebyshev: Some(0.95)`, opt-in);
#   - with BASE_SPH=path/to/an/older/sph, that binary on the shipped scene and on the Auto
#     one (the same scenes, another build: a change's gain measured in the same run);
#   - SPlisHSPlasH's DFSPH on the same scene (its timed run); and, after the rounds, an
#     untimed run of it at each size that measures its density at each step
#     (bench/splishsplash_density.py).
# BASE_SPH must read the shipped scene (its `omega`, in `sph` since the twelfth session).
# Usage: [BASE_SPH=/absolute/path/sph] bench/dfsph.sh [rounds=2] [sim_time=1.0] [peers_dir=../shared/peers]
# Needs PyPI (the SPlisHSPlasH wheel) on its first run. Prints the lines the table is made of.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
ROUNDS=${1:-2}
T=${2:-1.0}
PEERS=$(cd "${3:-$ROOT/../shared/peers}" && pwd)
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
cd "$ROOT"
cargo build --release -q -p sph-app
SCENE=scenes/dam_break_3d_dfsph.ron
SOLVER='Dfsph(tolerances: (max_density_error: 5e-4, max_iterations: 300), omega: Some(0.6))'
NEIGHBORS='neighbors: StoredList(skin: 0.0, rebuild_every: 1),'
grep -qF "$SOLVER" "$SCENE" && grep -q 'force: 0.25' "$SCENE" && grep -qF "$NEIGHBORS" "$SCENE" \
  || { echo "the scene's solver, step or neighbours changed: update this script" >&2; exit 1; }
ACC='Dfsph(tolerances: (max_density_error: 5e-4, max_iterations: 300), omega: Some(0.6), chebyshev: Some(0.95))'
sed "s/$NEIGHBORS/neighbors: Auto,/" "$SCENE" > "$OUT/auto_neighbors.ron"
sed "s/$SOLVER/$ACC/" "$SCENE" > "$OUT/chebyshev.ron"
bench() {
  local bin=$1 sc=$2
  shift 2
  echo "--- $bin bench $(basename "$sc") $* (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
  "$bin" bench "$sc" --threads 2 --sim-time "$T" "$@" 2>&1 \
    | grep -E "steps |wall time|iterations|front  |neighbours  |peak RSS|^  [a-z]"
}
ours() {
  for sc in "$SCENE" "$OUT/auto_neighbors.ron" "$OUT/chebyshev.ron"; do
    bench ./target/release/sph "$sc" "$@"
  done
  if [ -n "${BASE_SPH:-}" ]; then
    for sc in "$SCENE" "$OUT/auto_neighbors.ron"; do
      bench "$BASE_SPH" "$sc" "$@"
    done
  fi
}
VENV=${VENV:-/tmp/peers-venv}
splish() {
  echo "--- SPlisHSPlasH DFSPH $* (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
  OMP_NUM_THREADS=2 "$PEERS/splishsplash_dambreak.sh" --method DFSPH --stop "$T" "$@" 2>&1 \
    | grep -E "progress|steps:|Time sum: SimStep|Average number: DFSPH|mean_pressure|Maximum resident"
}
splish_density() {
  echo "--- SPlisHSPlasH DFSPH, its measured density (untimed) $*"
  LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libGLdispatch.so.0 OMP_NUM_THREADS=2 \
    "$VENV/bin/python" bench/splishsplash_density.py "$PEERS/splishsplash_run.py" --method DFSPH --stop "$T" "$@" 2>&1 \
    | grep -E "steps:|measured_density_error"
}
for round in $(seq "$ROUNDS"); do
  echo "=== round $round $(date +%T)"
  ours --particles 8000
  splish --radius 0.01585
  ours
  splish
done
splish_density --radius 0.01585
splish_density
echo "=== end $(date +%T) (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
