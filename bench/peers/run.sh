#!/usr/bin/env bash
# mpcgen against DAQP and qpOASES on the benchmark's 1050 closed-loop QPs per horizon and on the
# tests' public plants (180 QPs each), in one run: bash bench/peers/run.sh (from the repository
# root). Needs python3 (with venv) and a C and C++ compiler; installs DAQP, numpy and qpOASES
# (the cmeel build of the C++ library) from PyPI into bench/peers/.venv, and builds DAQP's C
# sources of the same version. Writes bench/results/peers.md, peers.csv and
# figure4_active_set.svg.
set -euo pipefail
cd "$(dirname "$0")/../.."
here=bench/peers
out=$here/out
mkdir -p "$out"
if [ ! -x "$here/.venv/bin/python" ]; then
  python3 -m venv "$here/.venv"
fi
"$here/.venv/bin/pip" install --quiet -r "$here/requirements.txt"
prefix=$("$here/.venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
c++ -O2 -std=c++17 -I"$prefix/include" "$here/qpoases_solve.cpp" -L"$prefix/lib" -lqpOASES \
  -Wl,-rpath,"$prefix/lib" -o "$out/qpoases_solve"
# DAQP's C library from the sources of the version in requirements.txt (its PyPI source
# package), with the flags of its own Python build, for the update + solve a C user pays for.
daqp_version=$(sed -n 's/^daqp==//p' "$here/requirements.txt")
rm -rf "$out/daqp-src" && mkdir -p "$out/daqp-src"
"$here/.venv/bin/pip" download --quiet --no-deps --no-binary daqp "daqp==$daqp_version" \
  -d "$out/daqp-src"
tar -xzf "$out/daqp-src/daqp-$daqp_version.tar.gz" -C "$out/daqp-src"
daqp_c="$out/daqp-src/daqp-$daqp_version/csrc"
cc -O3 -DPROFILING -fassociative-math -fno-signed-zeros -fno-trapping-math -I"$daqp_c/include" \
  "$here/daqp_solve.c" "$daqp_c"/src/*.c -lm -o "$out/daqp_solve_c"
# mpcgen and DAQP take turns, three times: the machine's speed drifts by tens of percent over
# minutes, and a ratio of two solvers timed minutes apart measured that drift. compare.py keeps
# each QP's best time over the turns (each turn is itself a best of three rounds).
rm -f "$out"/*.txt.turn*
for turn in 1 2 3; do
  cargo run --release -p mpcgen-bench --features solvers --bin peers -- "$out"
  "$here/.venv/bin/python" "$here/daqp_solve.py" "$out"
  "$out/daqp_solve_c" "$out"
  for f in "$out"/mpcgen_*.txt "$out"/daqp_*.txt; do
    cp "$f" "$f.turn$turn"
  done
done
"$out/qpoases_solve" "$out"
"$here/.venv/bin/python" "$here/compare.py" "$out" bench/results
cargo run --release -p mpcgen-bench --features solvers --bin peers -- plot "$out" bench/results
