# Shared by scripts/demo and scripts/test: install what is missing, configure build/.
# Sourced, not run.

tec_root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

# Debian packages every build of tec needs (tests and demo alike; chromium: the viewer's
# browser test, tests/io/view_browser.py; libclang-rt-14-dev: clang's sanitizer and libFuzzer runtimes,
# for scripts/sanitize, scripts/fuzz and the sanitizer subset of scripts/test).
tec_packages=(g++ clang cmake make libeigen3-dev libspectra-dev libnanoflann-dev catch2 gnuplot-nox
              libmujoco-dev libqhull-dev liburdfdom-dev liborocos-kdl-dev
              pybind11-dev python3-dev python3-numpy python3-scipy python3-pytest python3-matplotlib
              libcli11-dev nlohmann-json3-dev chromium libclang-rt-14-dev)

# tec_ensure_packages PKG...: installs the missing ones with apt-get (as root or via sudo);
# otherwise prints the exact command and stops.
tec_ensure_packages() {
  local missing=() pkg
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
      sudo="sudo"
    else
      echo "tec needs these Debian packages: ${missing[*]}" >&2
      echo "install them with:  sudo apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  echo "installing: ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# tec_configure [CMAKE_ARGS...]: a Release build in build/, reused on the next call.
tec_configure() {
  cmake -S "$tec_root" -B "$tec_root/build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
}

# tec_configure_clang [CMAKE_ARGS...]: the tests alone, built by clang at -O1, in build-clang/
# (tec supports GCC 12 and clang 14; -O1, and no examples, benchmarks, Python module, tec::compiled
# or snippet checks keep the second build short: those are built and run in the GCC build).
tec_configure_clang() {
  cmake -S "$tec_root" -B "$tec_root/build-clang" -DCMAKE_CXX_COMPILER=clang++ \
        -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O1 -DNDEBUG" \
        -DTEC_BUILD_EXAMPLES=OFF -DTEC_BUILD_BENCHMARKS=OFF -DTEC_BUILD_COMPILED=OFF -DTEC_TEST_SNIPPETS=OFF -DTEC_BUILD_PYTHON=OFF "$@" >/dev/null
}

tec_jobs() { nproc 2>/dev/null || echo 2; }

# tec_have_sanitizer FLAGS: does clang++ build and run a program with these -fsanitize flags
# (its runtime, libclang-rt-*-dev, is installed and the kernel's address layout suits it)?
tec_have_sanitizer() {
  command -v clang++ >/dev/null 2>&1 || return 1
  local probe
  probe=$(mktemp -d) || return 1
  printf '#include <vector>\nint main() { std::vector<int> v(3); return v[1]; }\n' > "$probe/probe.cpp"
  local ok=1
  clang++ -std=c++20 "$1" "$probe/probe.cpp" -o "$probe/probe" >/dev/null 2>&1 && "$probe/probe" >/dev/null 2>&1 && ok=0
  rm -rf "$probe"
  return $ok
}
