# lib.sh: what the CLI test scripts share. Sourced as `source lib.sh "$@"` by a script called
# SCRIPT SPARKSIM SOURCE_DIR WORK_DIR: sets sparksim, src and work (emptied), and defines fail
# and same_tree.
set -u -o pipefail
sparksim=$1
src=$2
work=$3
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

# same_tree A B: two datasets hold the same files, byte for byte (their run state in .sparksim/
# aside); data.yaml, which records the absolute dataset path, once its path line is dropped.
same_tree() {
  diff -r -x data.yaml -x .sparksim "$1" "$2" >/dev/null ||
    { diff -rq -x data.yaml -x .sparksim "$1" "$2" | head; return 1; }
  diff <(grep -v '^path:' "$1/data.yaml") <(grep -v '^path:' "$2/data.yaml") >/dev/null
}
