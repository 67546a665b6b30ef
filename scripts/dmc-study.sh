#!/bin/sh
# Read rate of `imsynth dmc read` on generated codes (docs/dmc.md).
set -u
bin=${IMSYNTH:-target/ci/imsynth}  # built by: cargo build --profile ci -p imsynth
dir=${TMPDIR:-/tmp}/dmc-study; mkdir -p "$dir"
printf '| surface | arc/R | view | noise | read |\n|---|---|---|---|---|\n'
for case in "plane 1 0" "plane 1 25" "plane 1 45" \
            "cylinder 0.4 20" "cylinder 0.8 20" "cylinder 1.0 30" "cylinder 1.3 20" "cylinder 1.6 20" \
            "sphere 0.2 20" "sphere 0.4 20" "sphere 0.8 20" "sphere 1.3 20"; do
  set -- $case
  for noise in 0 8; do
    img="$dir/$1-$2-$3-$noise.png"
    "$bin" dmc generate --text "IMSYNTH-17" --surface "$1" --arc "$2" --view-angle "$3" --noise "$noise" --out "$img" >/dev/null 2>&1 || { echo "| $1 | $2 | $3 | $noise | generate failed |"; continue; }
    r=""; [ "$1" != plane ] && r="--radius $(echo "10 / $2" | bc -l)"
    got=$("$bin" dmc read "$img" --symbol-size 10 $r 2>&1)
    [ "$got" = "IMSYNTH-17" ] && res=yes || res="no: ${got#imsynth: error: }"
    echo "| $1 | $2 | $3 | $noise | $res |"
  done
done
