#!/usr/bin/env bash
# Runs a real `sail` command on a bad input and holds it to the project's
# rule: it ends with exit code 1 (an error, not a signal or a silent
# success), and its message names the input and says what is wrong.
#
# usage: expect_clean_error.sh INPUT REGEX [--corrupt MODE SOURCE TARGET] -- COMMAND...
#   INPUT    the bad file or folder; its name must appear in the message
#   REGEX    an extended regular expression the message must match
#   --corrupt MODE SOURCE TARGET  first write TARGET as SOURCE corrupted:
#            zero-block zeroes 4 KiB at the middle, flip-bit flips one bit at
#            three fifths, bad-code renames a TorchScript class constant
#            (__buffers__) inside a model.pt, which LibTorch's parser dies on
set -uo pipefail
input=$1 regex=$2
shift 2
if [ "$1" = "--corrupt" ]; then
  mode=$2 source=$3 target=$4
  shift 4
  cp "$source" "$target"
  size=$(stat -c %s "$target")
  case "$mode" in
    zero-block) dd if=/dev/zero of="$target" bs=1 seek=$((size / 2)) count=4096 conv=notrunc status=none ;;
    flip-bit)
      at=$((size * 3 / 5))
      byte=$(od -An -tu1 -j "$at" -N1 "$target" | tr -d ' ')
      printf "$(printf '\\%03o' $((byte ^ 16)))" | dd of="$target" bs=1 seek="$at" conv=notrunc status=none ;;
    bad-code) LC_ALL=C sed -i 's/__buffers__ = \[\]/__bUffers__ = []/' "$target" ;;
    *) echo "expect_clean_error.sh: unknown corruption '$mode'" >&2; exit 2 ;;
  esac
  cmp -s "$source" "$target" && { echo "expect_clean_error.sh: $mode changed nothing in $target" >&2; exit 2; }
fi
[ "$1" = "--" ] && shift
out=$("$@" 2>&1)
rc=$?
echo "$out" | tail -5
if [ $rc -ge 128 ]; then
  echo "FAIL: ended by signal $((rc - 128)) on $input"
  exit 1
fi
if [ $rc -eq 0 ]; then
  echo "FAIL: accepted $input (exit 0)"
  exit 1
fi
if [ $rc -ne 1 ]; then
  echo "FAIL: exit code $rc, expected 1"
  exit 1
fi
name=$(basename "$input")
if ! grep -qF -- "$name" <<<"$out"; then
  echo "FAIL: the message does not name the input '$name'"
  exit 1
fi
if ! grep -qE -- "$regex" <<<"$out"; then
  echo "FAIL: the message does not say /$regex/"
  exit 1
fi
echo "ok: a clean error naming $name"
