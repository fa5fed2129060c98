#!/usr/bin/env bash
# Opens the real sandbox window under Xvfb, runs 60 frames, saves the window's own
# screenshot and checks it is a picture (more than a few distinct colours), not a blank frame.
# Usage: scripts/window-smoke.sh [DENTLAB_BINARY] [OUT.png]
set -euo pipefail
cd "$(dirname "$0")/.."
BIN="${1:-${CARGO_TARGET_DIR:-target}/debug/dentlab}"
OUT="${2:-$(mktemp -d)/window-smoke.png}"
rm -f "$OUT"
export VK_ICD_FILENAMES="${VK_ICD_FILENAMES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json}"
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  XDG_RUNTIME_DIR="$(mktemp -d)"; chmod 700 "$XDG_RUNTIME_DIR"; export XDG_RUNTIME_DIR
fi
timeout 300 xvfb-run -a -s "-screen 0 1280x720x24" \
  "$BIN" sandbox --no-journal --play --tool explode --frames 60 --screenshot "$OUT"
if [ ! -s "$OUT" ]; then
  echo "window smoke: no screenshot written" >&2
  exit 1
fi
COLOURS=$(/usr/bin/identify -format '%k' "$OUT")
SIZE=$(/usr/bin/identify -format '%wx%h' "$OUT")
echo "window smoke: $OUT, $SIZE, $COLOURS distinct colours"
if [ "$COLOURS" -lt 64 ]; then
  echo "window smoke: the window looks blank" >&2
  exit 1
fi
