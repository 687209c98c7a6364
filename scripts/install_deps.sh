#!/usr/bin/env bash
# Installs every Debian package toi needs to build, test and run (Debian bookworm).
# Safe to re-run: apt-get skips what is already installed.
set -euo pipefail
PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  dpkg-dev file                      # the Debian package: dpkg-shlibdeps (Depends), its check (file, ldd)
  libtorch-dev                       # LibTorch 1.13 (CPU)
  libopenblas0-openmp                # fast BLAS for LibTorch's matrix products
  libdnnl-dev                        # oneDNN headers (LibTorch links libdnnl2): AVX-512 fp32 GEMM
  libopencv-dev libopencv-contrib-dev  # OpenCV 4.6 + contrib (optflow: TV-L1)
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libxgboost-dev                     # XGBoost 1.7 C API (src/baselines)
  libgloo-dev                        # Gloo headers for c10d's ProcessGroupGloo (data-parallel train)
  zlib1g-dev
  pybind11-dev python3-dev python3-numpy  # the `toi` Python module (python/)
  python3-sklearn                    # reference metrics in tests/python
  python3-opencv                     # the reference YOLOX decode of tests/detect (cv2.dnn)
  python3-onnx                       # tests/detect/make_yolo_fixture.py writes the ONNX fixtures
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[install_deps] all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "[install_deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
