#!/usr/bin/env bash
# Syntax check for the Julia harness without a Julia install.
#
# Parses every `julia/**/*.jl` (or the files given as arguments) with tree-sitter-julia and fails
# with `file:line:col` for every ERROR or MISSING node in the syntax tree. This catches unbalanced
# `end`s, broken string literals, stray operators and the like; it does not type-check or resolve
# names, so it is a floor, not a substitute for running the harness under Julia.
#
# Needs node (v18+) and npm. The parser packages are installed once into a cache directory outside
# the repository (override with TS_JULIA_CACHE); the npm registry is only contacted on the first run.
#
# Usage: .ci/check-julia-syntax.sh [FILE.jl ...]
set -euo pipefail

repo_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cache="${TS_JULIA_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/flyonic/tree-sitter-julia}"
ts_version="0.21.1"
ts_julia_version="0.23.1"

command -v node >/dev/null || { echo "check-julia-syntax: node is not installed" >&2; exit 2; }

stamp="$cache/.installed-$ts_version-$ts_julia_version"
if [[ ! -f "$stamp" ]]; then
    command -v npm >/dev/null || { echo "check-julia-syntax: npm is not installed" >&2; exit 2; }
    mkdir -p "$cache"
    # Both packages ship prebuilt native bindings for linux-x64, so no compiler is needed.
    npm install --silent --no-audit --no-fund --no-save --prefix "$cache" \
        "tree-sitter@$ts_version" "tree-sitter-julia@$ts_julia_version" >&2
    touch "$stamp"
fi

if [[ $# -gt 0 ]]; then
    files=("$@")
else
    mapfile -t files < <(find "$repo_root/julia" -type f -name '*.jl' | sort)
fi
if [[ ${#files[@]} -eq 0 ]]; then
    echo "check-julia-syntax: no .jl files found" >&2
    exit 1
fi

TS_JULIA_MODULES="$cache/node_modules" node - "${files[@]}" <<'EOF'
const fs = require("fs");
const path = require("path");
const modules = process.env.TS_JULIA_MODULES;
const Parser = require(path.join(modules, "tree-sitter"));
const Julia = require(path.join(modules, "tree-sitter-julia"));

const parser = new Parser();
parser.setLanguage(Julia);

let failures = 0;
for (const file of process.argv.slice(2)) {
    const source = fs.readFileSync(file, "utf8");
    // The default 32 KiB input buffer rejects larger files; size it to the file.
    const tree = parser.parse(source, null, { bufferSize: 2 * source.length + 1024 });
    const cursor = tree.walk();
    let descend = true;
    for (;;) {
        if (descend) {
            const node = cursor.currentNode;
            if (node.type === "ERROR" || node.isMissing) {
                const { row, column } = node.startPosition;
                const what = node.isMissing ? `missing "${node.type}"` : "syntax error";
                const snippet = source.slice(node.startIndex, Math.min(node.endIndex, node.startIndex + 40));
                console.log(`${file}:${row + 1}:${column + 1}: ${what} near ${JSON.stringify(snippet)}`);
                failures += 1;
            }
        }
        if (descend && cursor.gotoFirstChild()) continue;
        if (cursor.gotoNextSibling()) { descend = true; continue; }
        if (!cursor.gotoParent()) break;
        descend = false;
    }
}
const n = process.argv.length - 2;
console.log(failures > 0 ? `check-julia-syntax: ${failures} problem(s) in ${n} file(s)`
                         : `check-julia-syntax: ${n} file(s) parse cleanly`);
process.exit(failures > 0 ? 1 : 0);
EOF
