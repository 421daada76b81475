#!/usr/bin/env bash
# check_report.sh REPORT.html [MIN_IMAGES]: opens the report in headless Chromium (Debian's
# chromium) and checks that the page loads without console messages (the report has no
# scripts: any message is an error) and that every image on it is present and decodes.
# A wrapper page loads the report in an iframe and writes what it finds into its own DOM,
# which --dump-dom prints.
set -u
report=$(realpath "$1")
min_images=${2:-1}
chromium=$(command -v chromium || command -v chromium-browser) || { echo "FAIL: no chromium (Debian package chromium)"; exit 1; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/check.html" <<HTML
<!DOCTYPE html><html><body><pre id="result">pending</pre>
<iframe id="frame" src="file://$report" style="width:1200px;height:900px"></iframe>
<script>
const frame = document.getElementById('frame');
frame.onload = () => {
  const doc = frame.contentDocument;
  if (!doc) { document.getElementById('result').textContent = 'no access to the report'; return; }
  const images = Array.from(doc.images);
  // Data-URI images are loaded before the frame's load event: complete, and decoded if naturalWidth > 0.
  const broken = images.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt || i.src.slice(0, 40));
  document.getElementById('result').textContent = 'images=' + images.length + ' broken=' + broken.length + ' [' + broken.join('; ') + ']';
};
</script></body></html>
HTML
dom=$(timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
  --disable-component-update --disable-sync --user-data-dir="$dir/profile" --allow-file-access-from-files \
  --enable-logging=stderr --v=0 --virtual-time-budget=20000 --dump-dom "file://$dir/check.html" 2> "$dir/stderr")
result=$(printf '%s' "$dom" | grep -o 'images=[0-9]* broken=[0-9]* \[[^]]*\]')
[ -n "$result" ] || { echo "FAIL: the check page did not finish: $(printf '%s' "$dom" | head -c 400)"; exit 1; }
images=$(printf '%s' "$result" | sed 's/images=\([0-9]*\).*/\1/')
broken=$(printf '%s' "$result" | sed 's/.*broken=\([0-9]*\).*/\1/')
[ "$broken" = 0 ] || { echo "FAIL: images that did not decode: $result"; exit 1; }
[ "$images" -ge "$min_images" ] || { echo "FAIL: $images images on the page, expected at least $min_images"; exit 1; }
if grep -q ':CONSOLE' "$dir/stderr"; then
  echo "FAIL: console messages:"; grep ':CONSOLE' "$dir/stderr"; exit 1
fi
echo "ok report: $images images decoded, no console messages"
