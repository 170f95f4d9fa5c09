#!/usr/bin/env bash
# Fetches public RGB-D sequences into data/<dataset>/ in the layouts the readers expect
# (src/io/replica.cpp, tum.cpp, icl.cpp). See usage() or README.md, "Getting the data".
set -euo pipefail

HIERSLAM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TOOLS="$HIERSLAM_ROOT/scripts/get_dataset_tools.py"

REPLICA_URL="https://cvg-data.inf.ethz.ch/nice-slam/data/Replica.zip"
REPLICA_SEQS=(office0 office1 office2 office3 office4 room0 room1 room2)
TUM_URL_BASE="https://cvg.cit.tum.de/rgbd/dataset"
# The sequences of the TUM RGB-D benchmark's categories (testing and debugging, handheld SLAM,
# robot SLAM, structure vs. texture, dynamic objects, 3D object reconstruction).
TUM_SEQS=(
  freiburg1_xyz freiburg1_rpy freiburg2_xyz freiburg2_rpy
  freiburg1_360 freiburg1_floor freiburg1_desk freiburg1_desk2 freiburg1_room
  freiburg2_360_hemisphere freiburg2_360_kidnap freiburg2_desk freiburg2_large_no_loop
  freiburg2_large_with_loop freiburg3_long_office_household
  freiburg2_pioneer_360 freiburg2_pioneer_slam freiburg2_pioneer_slam2 freiburg2_pioneer_slam3
  freiburg3_nostructure_notexture_far freiburg3_nostructure_notexture_near_withloop
  freiburg3_nostructure_texture_far freiburg3_nostructure_texture_near_withloop
  freiburg3_structure_notexture_far freiburg3_structure_notexture_near
  freiburg3_structure_texture_far freiburg3_structure_texture_near
  freiburg2_desk_with_person freiburg3_sitting_static freiburg3_sitting_xyz
  freiburg3_sitting_halfsphere freiburg3_sitting_rpy freiburg3_walking_static
  freiburg3_walking_xyz freiburg3_walking_halfsphere freiburg3_walking_rpy
  freiburg1_plant freiburg1_teddy freiburg2_coke freiburg2_dishes freiburg2_flowerbouquet
  freiburg2_flowerbouquet_brownbackground freiburg2_metallic_sphere freiburg2_metallic_sphere2
  freiburg3_cabinet freiburg3_large_cabinet freiburg3_teddy
)
ICL_URL_BASE="https://www.doc.ic.ac.uk/~ahanda"
ICL_SEQS=(living_room_traj0 living_room_traj1 living_room_traj2 living_room_traj3
          office_room_traj0 office_room_traj1 office_room_traj2 office_room_traj3)

usage() {
  cat <<EOF
Usage: scripts/get_dataset.sh [options] replica [SEQ...]   (default: all ${#REPLICA_SEQS[@]} scenes)
       scripts/get_dataset.sh [options] tum SEQ             (e.g. freiburg1_desk or rgbd_dataset_freiburg1_desk)
       scripts/get_dataset.sh [options] icl SEQ             (e.g. living_room_traj0, office_room_traj2)

Downloads the public archive, checks it, unpacks it into a temporary folder, checks the layout
the reader needs and only then moves it into DATA_DIR/<dataset>/. A sequence already there and
complete is left alone. An interrupted download resumes from its .part file on the next run.

Options:
  --data-dir DIR   where the datasets go (default: \$HIERSLAM_DATA_DIR, else data/ in the repository)
  --archive FILE   use this archive instead of downloading it (it is never deleted)
  --sha256 HEX     check the archive against this SHA-256 (the hosts publish no checksums)
  --keep-archive   keep the downloaded archive after unpacking (default: delete it once every
                   sequence it holds is unpacked)
  -h, --help       this text

Environment:
  HIERSLAM_DATA_MIRROR  a URL or a folder holding the archives under their public file names
                        (Replica.zip, rgbd_dataset_freiburg1_desk.tgz, living_room_traj0_frei_png.tar.gz,
                        livingRoom0.gt.freiburg, ...), used instead of the public hosts
EOF
}

die() {
  echo "get_dataset: error: $*" >&2
  exit 1
}
say() { echo "[get_dataset] $*"; }

join_by_space() { local IFS=' '; echo "$*"; }

# ---- Fetching ---------------------------------------------------------------------------------

DATA_DIR="${HIERSLAM_DATA_DIR:-$HIERSLAM_ROOT/data}"
ARCHIVE=""
SHA256=""
KEEP_ARCHIVE=0
UNPACK_DIR=""

cleanup() {
  if [ -n "$UNPACK_DIR" ] && [ -d "$UNPACK_DIR" ]; then rm -rf "$UNPACK_DIR"; fi
}
trap cleanup EXIT

# download URL FILE: into FILE.part (resumed if present), renamed to FILE once complete.
download() {
  local url="$1" file="$2"
  mkdir -p "$(dirname "$file")"
  say "downloading $url"
  local rc=0
  if command -v curl > /dev/null; then
    curl -fL --retry 3 --connect-timeout 30 -C - -o "$file.part" "$url" || rc=$?
  elif command -v wget > /dev/null; then
    wget -c -O "$file.part" "$url" || rc=$?
  else
    die "neither curl nor wget is installed"
  fi
  if [ "$rc" -ne 0 ]; then
    if [ -s "$file.part" ]; then
      die "download of $url failed (exit status $rc); the partial file $file.part is kept: run again to resume"
    fi
    rm -f "$file.part"
    die "download of $url failed (exit status $rc)"
  fi
  mv "$file.part" "$file"
}

# fetch NAME URL: prints the path of the archive NAME, from --archive (when $3 is "main"), the
# mirror, an earlier complete download, or URL. Sets FETCHED_IS_OURS=1 when the script
# downloaded it (so it may delete it).
FETCHED_IS_OURS=0
fetch() {
  local name="$1" url="$2" role="${3:-}" dir="$DATA_DIR/.downloads"
  FETCHED_IS_OURS=0
  if [ "$role" = main ] && [ -n "$ARCHIVE" ]; then
    [ -f "$ARCHIVE" ] || die "--archive $ARCHIVE: no such file"
    FETCHED="$ARCHIVE"
    return
  fi
  local mirror="${HIERSLAM_DATA_MIRROR:-}"
  if [ -n "$mirror" ] && [ -d "$mirror" ]; then
    [ -f "$mirror/$name" ] || die "the mirror folder $mirror (HIERSLAM_DATA_MIRROR) holds no $name"
    FETCHED="$mirror/$name"
    return
  fi
  if [ -n "$mirror" ]; then url="${mirror%/}/$name"; fi
  FETCHED_IS_OURS=1
  FETCHED="$dir/$name"
  if [ -f "$FETCHED" ]; then
    say "using the earlier download $FETCHED"
    return
  fi
  download "$url" "$FETCHED"
}

# bad_archive FILE WHY: a corrupt archive the script downloaded is deleted, so that the next
# run fetches it again; one the user gave is left as it is.
bad_archive() {
  local file="$1" why="$2"
  if [ "$FETCHED_IS_OURS" -eq 1 ]; then
    rm -f "$file"
    die "$file $why; it was deleted, run again to download it anew (nothing was unpacked into $DATA_DIR)"
  fi
  die "$file $why (nothing was unpacked into $DATA_DIR)"
}

check_sha256() {
  local file="$1"
  [ -n "$SHA256" ] || return 0
  say "checking the SHA-256 of $file"
  local actual
  actual="$(sha256sum "$file" | cut -d' ' -f1)"
  if [ "$actual" != "${SHA256,,}" ]; then
    bad_archive "$file" "has SHA-256 $actual, not the expected $SHA256"
  fi
}

new_unpack_dir() {
  mkdir -p "$1"
  UNPACK_DIR="$(mktemp -d "$1/.unpack.XXXXXX")"
}

untar() {
  local file="$1"
  say "unpacking $file"
  local log="$UNPACK_DIR.log"
  if ! tar -xzf "$file" -C "$UNPACK_DIR" 2> "$log"; then
    local why
    why="$(head -c 400 "$log")"
    rm -f "$log"
    bad_archive "$file" "is corrupt or truncated (tar: ${why//$'\n'/ })"
  fi
  rm -f "$log"
}

# check_layout KIND DIR [ROOT]: the reader's files are there, or an error naming what is missing.
check_layout() {
  local what
  if ! what="$(python3 "$TOOLS" check "$@" 2>&1)"; then
    echo "$what"
    return 1
  fi
  echo "$what"
}

# ---- Replica (NICE-SLAM renders) --------------------------------------------------------------

get_replica() {
  local seqs=("$@") todo=() seq
  [ ${#seqs[@]} -gt 0 ] || seqs=("${REPLICA_SEQS[@]}")
  for seq in "${seqs[@]}"; do
    [[ " ${REPLICA_SEQS[*]} " == *" $seq "* ]] ||
      die "unknown replica sequence \"$seq\"; the known ones are: $(join_by_space "${REPLICA_SEQS[@]}")"
  done
  local root="$DATA_DIR/replica"
  for seq in "${seqs[@]}"; do
    local what
    if what="$(check_layout replica "$root/$seq" "$root")"; then
      say "replica/$seq is already complete ($what): nothing to do"
    else
      todo+=("$seq")
    fi
  done
  [ ${#todo[@]} -gt 0 ] || return 0

  fetch Replica.zip "$REPLICA_URL" main
  local zip="$FETCHED"
  check_sha256 "$zip"
  new_unpack_dir "$root"
  say "unpacking $(join_by_space "${todo[@]}") from $zip"
  local patterns=("Replica/cam_params.json") rc=0
  for seq in "${todo[@]}"; do patterns+=("Replica/$seq/*"); done
  unzip -q "$zip" "${patterns[@]}" -d "$UNPACK_DIR" 2> "$UNPACK_DIR.log" || rc=$?
  # unzip's status 11 is "a pattern matched nothing": the layout check below names what is missing.
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 11 ]; then
    local why
    why="$(head -c 400 "$UNPACK_DIR.log")"
    rm -f "$UNPACK_DIR.log"
    bad_archive "$zip" "is corrupt or truncated (unzip status $rc: ${why//$'\n'/ })"
  fi
  rm -f "$UNPACK_DIR.log"

  local unpacked="$UNPACK_DIR/Replica"
  for seq in "${todo[@]}"; do
    local what
    what="$(check_layout replica "$unpacked/$seq" "$unpacked")" ||
      die "$zip does not hold a complete replica/$seq: $what (nothing of it was moved into $root)"
    say "replica/$seq: $what"
  done
  if [ ! -f "$root/cam_params.json" ]; then mv "$unpacked/cam_params.json" "$root/cam_params.json"; fi
  for seq in "${todo[@]}"; do
    rm -rf "${root:?}/$seq"
    mv "$unpacked/$seq" "$root/$seq"
    say "replica/$seq is in $root/$seq: build/bin/hierslam_run --dataset replica --seq $seq"
  done

  local all=1
  for seq in "${REPLICA_SEQS[@]}"; do [ -d "$root/$seq/results" ] || all=0; done
  if [ "$FETCHED_IS_OURS" -eq 1 ] && [ "$KEEP_ARCHIVE" -eq 0 ]; then
    if [ "$all" -eq 1 ]; then
      rm -f "$zip"
    else
      say "keeping $zip for the scenes not unpacked yet (delete it when done)"
    fi
  fi
}

# ---- TUM RGB-D --------------------------------------------------------------------------------

get_tum() {
  [ $# -eq 1 ] || die "tum takes one sequence, e.g. freiburg1_desk; the known ones are: $(join_by_space "${TUM_SEQS[@]}")"
  local short="${1#rgbd_dataset_}"
  [[ " ${TUM_SEQS[*]} " == *" $short "* ]] ||
    die "unknown tum sequence \"$1\"; the known ones are: $(join_by_space "${TUM_SEQS[@]}")"
  local name="rgbd_dataset_$short" group="${short%%_*}"
  local root="$DATA_DIR/tum" what
  if what="$(check_layout tum "$root/$name")"; then
    say "tum/$name is already complete ($what): nothing to do"
    return 0
  fi

  fetch "$name.tgz" "$TUM_URL_BASE/$group/$name.tgz" main
  local tgz="$FETCHED"
  check_sha256 "$tgz"
  new_unpack_dir "$root"
  untar "$tgz"
  local seq_dir
  seq_dir="$(python3 "$TOOLS" find-dir "$UNPACK_DIR" rgb.txt 2>&1)" ||
    die "$tgz is no TUM RGB-D sequence: $seq_dir (nothing was moved into $root)"
  what="$(check_layout tum "$seq_dir")" ||
    die "$tgz does not hold a complete TUM sequence: $what (nothing was moved into $root)"
  rm -rf "${root:?}/$name"
  mv "$seq_dir" "$root/$name"
  say "tum/$name ($what) is in $root/$name: build/bin/hierslam_run --dataset tum --seq $name"
  if [ "$FETCHED_IS_OURS" -eq 1 ] && [ "$KEEP_ARCHIVE" -eq 0 ]; then rm -f "$tgz"; fi
}

# ---- ICL-NUIM (TUM-format archives, converted) ------------------------------------------------

get_icl() {
  [ $# -eq 1 ] || die "icl takes one sequence; the known ones are: $(join_by_space "${ICL_SEQS[@]}")"
  local seq="${1%_frei_png}"
  [[ " ${ICL_SEQS[*]} " == *" $seq "* ]] ||
    die "unknown icl sequence \"$1\"; the known ones are: $(join_by_space "${ICL_SEQS[@]}")"
  local n="${seq: -1}" archive gt
  if [[ "$seq" == living_room_* ]]; then
    archive="living_room_traj${n}_frei_png.tar.gz"
    gt="livingRoom${n}.gt.freiburg"
  else
    archive="traj${n}_frei_png.tar.gz"
    gt="traj${n}.gt.freiburg"
  fi
  local root="$DATA_DIR/icl" what
  if what="$(check_layout icl "$root/$seq")"; then
    say "icl/$seq is already complete ($what): nothing to do"
    return 0
  fi

  fetch "$archive" "$ICL_URL_BASE/$archive" main
  local tgz="$FETCHED" tgz_ours="$FETCHED_IS_OURS"
  check_sha256 "$tgz"
  new_unpack_dir "$root"
  mkdir "$UNPACK_DIR/archive"
  local archive_root="$UNPACK_DIR"
  UNPACK_DIR="$archive_root/archive"
  untar "$tgz"
  UNPACK_DIR="$archive_root"
  local src
  src="$(python3 "$TOOLS" find-dir "$UNPACK_DIR/archive" associations.txt 2>&1)" ||
    die "$tgz is no ICL-NUIM TUM-format sequence: $src (nothing was moved into $root)"
  # The ground truth: in the archive when it is there, else from the page's VaFRIC folder.
  local gt_file="$src/$gt" gt_ours=0
  if [ ! -f "$gt_file" ]; then
    fetch "$gt" "$ICL_URL_BASE/VaFRIC/$gt"
    gt_file="$FETCHED"
    gt_ours="$FETCHED_IS_OURS"
  fi
  say "converting to the icl layout (image/, depth/, trajectory.log, cam_params.json)"
  what="$(python3 "$TOOLS" convert-icl "$src" "$gt_file" "$UNPACK_DIR/$seq" 2>&1)" ||
    die "cannot convert $tgz: $what (nothing was moved into $root)"
  local checked
  checked="$(check_layout icl "$UNPACK_DIR/$seq")" ||
    die "the converted $seq is incomplete: $checked (nothing was moved into $root)"
  rm -rf "${root:?}/$seq"
  mv "$UNPACK_DIR/$seq" "$root/$seq"
  say "icl/$seq ($what) is in $root/$seq: build/bin/hierslam_run --dataset icl --seq $seq"
  if [ "$KEEP_ARCHIVE" -eq 0 ]; then
    if [ "$tgz_ours" -eq 1 ]; then rm -f "$tgz"; fi
    if [ "$gt_ours" -eq 1 ]; then rm -f "$gt_file"; fi
  fi
}

# ---- Command line -----------------------------------------------------------------------------

ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --data-dir) [ $# -ge 2 ] || die "--data-dir needs a folder"; DATA_DIR="$2"; shift 2 ;;
    --archive) [ $# -ge 2 ] || die "--archive needs a file"; ARCHIVE="$2"; shift 2 ;;
    --sha256) [ $# -ge 2 ] || die "--sha256 needs a hex digest"; SHA256="$2"; shift 2 ;;
    --keep-archive) KEEP_ARCHIVE=1; shift ;;
    -h | --help) usage; exit 0 ;;
    -*) usage >&2; die "unknown option $1" ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
[ ${#ARGS[@]} -ge 1 ] || { usage >&2; exit 2; }
if [ -n "$ARCHIVE" ]; then
  [ -f "$ARCHIVE" ] || die "--archive $ARCHIVE: no such file"
  ARCHIVE="$(cd "$(dirname "$ARCHIVE")" && pwd)/$(basename "$ARCHIVE")"
fi
mkdir -p "$DATA_DIR"
DATA_DIR="$(cd "$DATA_DIR" && pwd)"

dataset="${ARGS[0]}"
case "$dataset" in
  replica) get_replica "${ARGS[@]:1}" ;;
  tum) get_tum "${ARGS[@]:1}" ;;
  icl) get_icl "${ARGS[@]:1}" ;;
  *) die "unknown dataset \"$dataset\"; the datasets are: replica, tum, icl (ScanNet needs its terms of use signed: http://www.scan-net.org/)" ;;
esac
