#!/usr/bin/env bash
# `cmake --install BUILD --prefix P`, then examples/cpp built against P alone
# (find_package(toi CONFIG REQUIRED), toi::infer) and run on a run that P's own `toi` trained.
#   consumer_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
BUILD="$1" SRC="$2"
WORK="$BUILD/install-test"
P="$WORK/prefix"
rm -rf "$WORK"
mkdir -p "$WORK"
cmake --install "$BUILD" --prefix "$P" > "$WORK/install.log"
for f in bin/toi include/toi/infer/streaming_estimator.h share/toi/configs/paper.yaml; do
  [ -e "$P/$f" ] || { echo "install: $P/$f missing" >&2; exit 1; }
done
# Libraries under GNUInstallDirs' libdir (Debian: lib/x86_64-linux-gnu), the module in dist-packages.
for pattern in "*/cmake/toi/toiConfig.cmake" "*/toi/libtoi_infer.a" "*/dist-packages/toi.*.so"; do
  [ -n "$(find "$P/lib" -path "$pattern" | head -1)" ] || { echo "install: nothing like $P/lib/$pattern" >&2; exit 1; }
done

# The consumer sees only the prefix: no toi source folder on its include path.
cmake -S "$SRC/examples/cpp" -B "$WORK/example" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$P" > "$WORK/configure.log"
cmake --build "$WORK/example" > "$WORK/build.log"
if grep -q -- "-I$SRC/src" "$WORK/example/build.ninja"; then
  echo "the example compiles against the source tree, not the installed headers" >&2; exit 1
fi

# A deployed program carries no training code: toi::infer's link interface names no toi::train,
# and the example holds no function of toi::train (TrainConfig's field visitor and its implicit
# destructor, which the compiler may emit out of line wherever an ExperimentConfig dies, are
# config data).
targets=$(find "$P/lib" -name toiTargets.cmake)
infer_links=$(grep -A3 'set_target_properties(toi::infer ' "$targets" | grep INTERFACE_LINK_LIBRARIES)
if [[ "$infer_links" == *"toi::train"* ]]; then echo "toi::infer links toi::train: $infer_links" >&2; exit 1; fi
if nm -C "$WORK/example/toi_stream" | grep ' toi::train::' | grep -v -E 'TrainConfig::(visit|~TrainConfig)'; then
  echo "the example carries training code (above)" >&2; exit 1
fi

# A run to stream: the installed toi trains the image-free network on two synthetic drives.
"$P/bin/toi" synth --out "$WORK/synth" --drives 2 --frames 24 --seed 3 > "$WORK/synth.log" 2>&1
"$P/bin/toi" train --config "$SRC/configs/image_free/net.yaml" --set train.epochs=1 --set train.eval_every=0 \
  --annotations "$WORK/synth/annotations/toi" --out "$WORK/run" > "$WORK/train.log" 2>&1
"$WORK/example/toi_stream" "$WORK/run" 12 | tee "$WORK/stream.log"
grep -q "^streamed 12 frames" "$WORK/stream.log"
echo "consumer: installed, built against $P, streamed"
