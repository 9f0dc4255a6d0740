#!/bin/bash
# Copy each new checkpoint of running training runs to runs/snaps/<run>/<samples>/ (checkpoint.json +
# checkpoint.safetensors: enough for `pacer-plus train --resume SNAP --export FILE --export-only`),
# so checkpoints between the 5-minute saves can be scored and averaged later
# (training/average_policies.py). Usage: training/probes/snapshots.sh RUN_DIR... (loops until killed)
set -euo pipefail
while true; do
  for run in "$@"; do
    [ -f "$run/checkpoint.json" ] || continue
    samples=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['progress']['samples'])" "$run/checkpoint.json" 2>/dev/null) || continue
    dest="runs/snaps/$(basename "$run")/$samples"
    [ -d "$dest" ] && continue
    mkdir -p "$dest.tmp"
    cp "$run/checkpoint.json" "$run/checkpoint.safetensors" "$dest.tmp/" && mv "$dest.tmp" "$dest"
  done
  sleep 30
done
