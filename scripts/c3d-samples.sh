#!/usr/bin/env bash
# Fetch the c3d.org sample set, as the c3dio repository keeps it, into DIR (default
# target/c3d-samples), for `STS_LAB_C3D_SAMPLES=DIR cargo test --release --test c3d_samples`.
# Needs git and the network; writes only DIR.
set -euo pipefail
dir="${1:-target/c3d-samples}"
commit=7950807d12f78a63837d84cc316ccbcf64b48d30
if [ ! -d "$dir/.git" ]; then
    git clone --quiet --filter=blob:none --no-checkout https://github.com/biomechanics-foundation/c3dio "$dir"
fi
git -C "$dir" checkout --quiet "$commit" -- tests/c3d_org_samples
echo "c3d samples in $dir/tests/c3d_org_samples: $(find "$dir/tests/c3d_org_samples" -iname '*.c3d' | wc -l) files"
