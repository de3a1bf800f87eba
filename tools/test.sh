#!/usr/bin/env bash
# Builds armd (installing missing packages first) and runs every test with CTest; then
# the same unit tests under ASan + UBSan (tools/sanitize.sh) and each libFuzzer target for
# FUZZ_SECONDS (tools/fuzz.sh, 60 s by default). ARMD_QUICK_TEST=1 runs CTest only.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
ctest --test-dir build --output-on-failure -j "$(nproc)"
[ "${ARMD_QUICK_TEST:-0}" = 1 ] && exit 0

# Needed only by the sanitizer and fuzzing runs.
test_packages=(clang-14 libfuzzer-14-dev libclang-rt-14-dev)
missing=()
for p in "${test_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
bash tools/sanitize.sh
bash tools/fuzz.sh
