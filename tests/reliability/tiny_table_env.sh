# Sourced by the table tests (with $comac and $here set): a temporary working folder, removed
# at exit, one thread a run, and the tiny preset's source model pre-trained into pt/.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
export COMAC_THREADS=1
"$comac" pretrain --preset "$here/tiny_preset.json" --out pt >/dev/null
