#!/bin/sh
# Build and run the C reference backprojector (bp_ref.c) as BENCHMARKS.md measures it:
# radar-model/benches/c/run.sh [PULSES]  -> one JSON line.
set -e
here=$(dirname "$0")
out=${TMPDIR:-/tmp}/twin-bp-ref
gcc -O3 -march=native -ffast-math -fopenmp "$here/bp_ref.c" -o "$out" -lm
"$out" "${1:-2000}"
