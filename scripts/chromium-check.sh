#!/usr/bin/env bash
# Open a report in headless Chromium, offline, and say what the browser found. Run as root: it
# installs Debian's `chromium` if missing (nothing is left running: each Chromium exits by itself).
#   scripts/chromium-check.sh REPORT_DIR OUT_DIR
# writes OUT_DIR/result.json (images, broken images, links, dead links, external references),
# OUT_DIR/console.txt (the page's console messages) and OUT_DIR/first_screen.png.
set -euo pipefail
report=$(cd "${1:?usage: chromium-check.sh REPORT_DIR OUT_DIR}" && pwd)
out=${2:?usage: chromium-check.sh REPORT_DIR OUT_DIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
if ! command -v chromium >/dev/null; then
  if [ "$(id -u)" != 0 ]; then echo "chromium-check.sh: chromium is missing and installing it needs root" >&2; exit 1; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y chromium >"$out/apt.log" 2>&1 ||
    { apt-get update >>"$out/apt.log" 2>&1 && apt-get install -y chromium >>"$out/apt.log" 2>&1; }
fi
# offline: every host name fails to resolve
# a profile of its own in OUT_DIR, so the machine's ~/.config is never written
flags=(--headless --no-sandbox --disable-gpu --allow-file-access-from-files --user-data-dir="$out/profile"
  --no-first-run --disable-background-networking --disable-component-update --disable-sync
  --host-resolver-rules="MAP * ~NOTFOUND" --virtual-time-budget=30000)
sed "s#REPORT_URL#file://$report/index.html#" "$(dirname "$0")/chromium-check.html" >"$out/check.html"
chromium "${flags[@]}" --enable-logging=stderr --v=0 --dump-dom "file://$out/check.html" \
  >"$out/dom.html" 2>"$out/chromium.log"
grep -o 'data-result="[^"]*"' "$out/dom.html" | sed -e 's/^data-result="//' -e 's/"$//' -e 's/&quot;/"/g' >"$out/result.json"
{ grep ':CONSOLE' "$out/chromium.log" || true; } >"$out/console.txt"
chromium "${flags[@]}" --window-size=1280,800 --screenshot="$out/first_screen.png" \
  "file://$report/index.html" >/dev/null 2>>"$out/chromium.log"
