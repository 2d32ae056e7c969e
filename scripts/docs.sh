#!/usr/bin/env bash
# The docs book (docs/, mdBook): check every link of README.md and of the book's pages
# (xtask/src/docs.rs), then build the book into target/book/ (docs/book.toml).
# Installs mdBook when missing: pinned, `cargo install --locked` into target/tools/ (135 s,
# about 200 crates, on this 2-core machine while other builds ran).
# Needs: cargo. Usage: ./scripts/docs.sh
set -euo pipefail
cd "$(dirname "$0")/.."

MDBOOK_VERSION=0.4.52
mdbook=target/tools/bin/mdbook
if [ "$("$mdbook" --version 2>/dev/null)" != "mdbook v$MDBOOK_VERSION" ]; then
  echo "installing mdbook $MDBOOK_VERSION into target/tools/"
  cargo install --quiet mdbook --version "$MDBOOK_VERSION" --locked --root target/tools
fi

# Every relative link and #anchor of README.md and docs/src/**/*.md, and every include.
cargo run --quiet -p xtask -- docs --check-links

"$mdbook" build docs
echo "book: $(pwd)/target/book/index.html"
