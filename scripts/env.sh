# Sourced by scripts/*: puts cargo-installed tools and the npm tools (binaryen's wasm-opt) on PATH.
# shellcheck shell=bash
GPMDS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export GPMDS_ROOT
export PATH="$GPMDS_ROOT/node_modules/.bin:${CARGO_HOME:-$HOME/.cargo}/bin:$PATH"

# Pinned tool versions (keep in sync with Trunk.toml, Cargo.toml and package.json).
GPMDS_TRUNK_VERSION="0.21.14"
GPMDS_WASM_BINDGEN_VERSION="0.2.130"
GPMDS_WASM_OPT_VERSION="132"

section() {
  printf '\n\033[1m==== %s ====\033[0m\n' "$*"
}
