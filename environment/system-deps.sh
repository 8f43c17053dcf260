#!/usr/bin/env bash
# Debian packages the project needs outside Python: a local MathJax 2.7 (the book is served offline),
# the BLAS and LAPACK that OpenSees's Linux library (openseespylinux, the [fe] extra) loads and, for the
# rendered-book test, headless Chromium with its driver. Installs what is missing when
# it can (root or sudo, apt-get); otherwise says what to install. Never fails the caller.
#   environment/system-deps.sh book    -> libjs-mathjax libblas3 liblapack3
#   environment/system-deps.sh test    -> libjs-mathjax libblas3 liblapack3 chromium chromium-driver
want=(libjs-mathjax libblas3 liblapack3)
[ "${1:-book}" = "test" ] && want+=(chromium chromium-driver)
missing=()
for p in "${want[@]}"; do
  case $p in
    libjs-mathjax) [ -f /usr/share/javascript/mathjax/MathJax.js ] || missing+=("$p") ;;
    libblas3|liblapack3) dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p") ;;
    chromium) command -v chromium >/dev/null 2>&1 || missing+=("$p") ;;
    chromium-driver) command -v chromedriver >/dev/null 2>&1 || missing+=("$p") ;;
  esac
done
[ ${#missing[@]} -eq 0 ] && exit 0
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then SUDO="sudo"; else
    echo "note: missing system packages: ${missing[*]} (install them with: sudo apt-get install ${missing[*]})" >&2
    exit 0
  fi
fi
if command -v apt-get >/dev/null 2>&1; then
  echo "installing system packages: ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq >/dev/null 2>&1 || true
  $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null 2>&1 || echo "note: apt-get could not install ${missing[*]}" >&2
else
  echo "note: missing system packages: ${missing[*]} (not a Debian system: install their equivalents)" >&2
fi
exit 0
