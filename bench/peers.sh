#!/usr/bin/env bash
# sph against its peers on the 3D dam break of ../shared/peers, back to back in one run, so the
# ratios compare numbers taken on the same machine in the same minutes (it is shared and noisy).
# Usage: bench/peers.sh [sim_time_s=0.2] [peers_dir=../shared/peers]
# sph runs its WCSPH (Auto), DFSPH and IISPH (`--solver`) on the benchmark scene, the shipped
# DFSPH scene (scenes/dam_break_3d_dfsph.ron: SPlisHSPlasH's kernel, tolerance and viscosity),
# and, unless GRID=0, WCSPH on the cell grid (the slowest run; GRID=0, exactly, skips it).
# Needs crates.io (salva's first build) and PyPI (the SPlisHSPlasH wheel). Prints each code's
# raw output, then a markdown table of fluid particle-steps per second and the ratios.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SIM=${1:-0.2}
PEERS=$(cd "${2:-$ROOT/../shared/peers}" && pwd)
OUT=$(mktemp -d)
cd "$ROOT"
cargo build --release -q -p sph-app
echo "=== sph (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
./target/release/sph bench --sim-time "$SIM" --format json | tee "$OUT/sph.json"
for solver in dfsph iisph; do
  echo "=== sph --solver $solver (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
  ./target/release/sph bench --sim-time "$SIM" --solver "$solver" --format json | tee "$OUT/sph_$solver.json"
done
echo "=== sph scenes/dam_break_3d_dfsph.ron (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
./target/release/sph bench scenes/dam_break_3d_dfsph.ron --sim-time "$SIM" --format json | tee "$OUT/sph_dfsph_scene.json"
if [ "${GRID:-1}" != 0 ]; then
  echo "=== sph --neighbors Grid (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
  ./target/release/sph bench --sim-time "$SIM" --neighbors Grid --format json | tee "$OUT/sph_grid.json"
fi
echo "=== salva3d (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
"$PEERS/salva_dambreak/run.sh" "$SIM" 1 | tee "$OUT/salva.txt"
echo "=== SPlisHSPlasH DFSPH (loadavg $(cut -d' ' -f1-3 /proc/loadavg))"
"$PEERS/splishsplash_dambreak.sh" --method DFSPH --stop "$SIM" 2>&1 | tee "$OUT/splish.txt"
python3 - "$OUT" "$SIM" <<'PY'
import json, os, re, sys
out, sim = sys.argv[1], sys.argv[2]
rows = []
for name, f in (("sph WCSPH f32, Auto (stored list)", "sph.json"), ("sph DFSPH f32, Auto", "sph_dfsph.json"),
                ("sph IISPH f32, Auto", "sph_iisph.json"),
                ("sph DFSPH f32, scenes/dam_break_3d_dfsph.ron", "sph_dfsph_scene.json"),
                ("sph WCSPH f32, grid", "sph_grid.json")):
    if not os.path.exists(f"{out}/{f}"):
        continue
    d = json.load(open(f"{out}/{f}"))
    front = d.get("front_vs_martin_moyce") or {}
    its = d.get("density_iterations_per_step")
    extra = f" ({its:.2f} + {d['divergence_iterations_per_step']:.2f} iterations/step)" if its is not None else ""
    if "max_deviation" in front:
        extra += f", front max deviation {100 * front['max_deviation']:.1f}%"
    rows.append((name + extra, d["particles"], d["steps"], d["wall_s"], d["particle_steps_per_s"]))
salva = open(f"{out}/salva.txt").read()
m = re.search(r"RESULT .*?steps=(\d+).*?wall_s=([\d.]+)", salva)
n = re.search(r"fluid=(\d+)", salva)
if m:
    steps, wall = int(m.group(1)), float(m.group(2))
    fluid = int(n.group(1)) if n else 31250
    rows.append(("salva3d 0.11 DFSPH", fluid, steps, wall, fluid * steps / wall))
splish = open(f"{out}/splish.txt").read()
p = re.search(r"particles: (\d+)", splish); s = re.search(r"steps: (\d+)", splish)
w = re.search(r"sim_wall_seconds \(steps only\): ([\d.]+)", splish)
if p and s and w:
    rows.append(("SPlisHSPlasH 2.19 DFSPH", int(p.group(1)), int(s.group(1)), float(w.group(1)),
                 int(p.group(1)) * int(s.group(1)) / float(w.group(1))))
base = rows[0][4]
print(f"\n3D dam break, dx = 0.02 m, {sim} s simulated, one run:\n")
print("| code | fluid particles | steps | stepping wall s | fluid particle-steps/s | sph (Auto) ÷ this, particle-steps/s |")
print("|---|---|---|---|---|---|")
for name, fl, st, wa, pss in rows:
    print(f"| {name} | {fl} | {st} | {wa:.1f} | {pss:.3g} | {base / pss:.2f} |")
# time to reach the simulated time is what a user waits for: steps differ by solver
print("\n| code | stepping wall s for the same simulated time | sph (Auto) time ÷ this |")
print("|---|---|---|")
for name, fl, st, wa, pss in rows:
    print(f"| {name} | {wa:.1f} | {rows[0][3] / wa:.2f} |")
PY
