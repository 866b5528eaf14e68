#!/usr/bin/env bash
# `run --video` checked by ffprobe, the real reader: the frame count, size and rate of an MP4, a
# WebM and a GIF made without PNG frames; an odd size padded to even for H.264; no partial file
# left; a full disk is exit 1, not a broken file; ffmpeg dies with a SIGKILLed softcontact; a missing ffmpeg or a bad path is one line and
# exit 2 before any work.
# Usage: video.sh BIN_DIR SCENES_DIR
set -euo pipefail
bin=$(cd "$1" && pwd) scenes=$(cd "$2" && pwd)
sc="$bin/softcontact"
w=$(mktemp -d)
trap 'rm -rf "$w"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
probe() {  # width,height,rate,frames of the first video stream
  ffprobe -v error -count_frames -select_streams v:0 \
    -show_entries stream=width,height,r_frame_rate,nb_read_frames -of csv=p=0 "$1"
}
fig6="$scenes/fig6_kidney_probe.json"

"$sc" run "$fig6" --frames 12 --width 320 --height 180 --no-images --video "$w/a.mp4" --out "$w/a" -q
got=$(probe "$w/a.mp4")
[ "$got" = "320,180,30/1,12" ] || fail "mp4: expected 320,180,30/1,12, ffprobe says $got"
ls "$w/a" | grep -q '^frame_' && fail "--no-images --video wrote PNG frames"
/usr/bin/python3 -c "import json,sys; v=json.load(open('$w/a/run.json'))['video']; sys.exit(0 if v['frames']==12 else 1)" \
  || fail "run.json: expected video.frames = 12"

# The PNG frames and the video together; another container; a rate the scene sets.
"$sc" run "$fig6" --frames 6 --width 160 --height 90 --set /render/fps=24 --video "$w/b.webm" --out "$w/b" -q
got=$(probe "$w/b.webm")
[ "$got" = "160,90,24/1,6" ] || fail "webm: expected 160,90,24/1,6, ffprobe says $got"
[ "$(ls "$w/b" | grep -c '^frame_')" = 6 ] || fail "expected 6 PNG frames beside the webm"

"$sc" run "$fig6" --frames 5 --width 161 --height 91 --no-images --video "$w/c.gif" --out "$w/c" -q
got=$(probe "$w/c.gif")
case "$got" in 161,91,*,5) ;; *) fail "gif: expected 161x91 and 5 frames, ffprobe says $got" ;; esac
"$sc" run "$fig6" --frames 3 --width 161 --height 91 --no-images --video "$w/d.mp4" --out "$w/d" -q
got=$(probe "$w/d.mp4")
[ "$got" = "162,92,30/1,3" ] || fail "odd-sized mp4: expected padding to 162x92, ffprobe says $got"
ls -a "$w" | grep -q partial && fail "a partial video file was left"

# A full disk (a file-size limit with SIGXFSZ ignored: writes fail with EFBIG). ffmpeg exits 0
# for an MP4 or WebM it could not finish; the file is read back, so the run is exit 1 and says
# so, and no broken video is left under the name.
for ext in mp4 webm; do
  set +e
  err=$(bash -c "trap '' XFSZ; ulimit -f 60; exec '$sc' run '$scenes/fig4_two_tumours.json' --set /render/fps=120 \
    --frames 30 --width 1920 --height 1080 --no-images --video '$w/full.$ext' --out '$w/full_$ext' -q" 2>&1)
  code=$?
  set -e
  [ "$code" = 1 ] || fail "full disk, $ext: expected exit 1, got $code ($err)"
  [[ "$err" == *"frames (a full disk?)"* || "$err" == *"ffmpeg failed"* ]] || fail "full disk, $ext: $err"
  [ -e "$w/full.$ext" ] && fail "full disk, $ext: a broken video was left"
done

# softcontact SIGKILLed while ffmpeg encodes: ffmpeg dies with it (its parent-death signal), not
# finishing on EOF under init. Only its partial file may be left (SIGKILL runs no clean-up).
"$sc" run "$scenes/fig4_two_tumours.json" --set /render/fps=120 --frames 2000 --width 640 --height 360 \
  --no-images --video "$w/killed.mp4" --out "$w/killed" -q 2>/dev/null &
pid=$!
for _ in $(seq 200); do pgrep -f "partial-$pid" >/dev/null && break; sleep 0.05; done
ff=$(pgrep -f "partial-$pid") || fail "kill -9: ffmpeg did not start"
kill -KILL "$pid"; wait "$pid" 2>/dev/null || true
alive() { [ -r "/proc/$1/stat" ] && [ "$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null)" != Z ]; }  # a zombie is gone
for _ in $(seq 40); do alive "$ff" || break; sleep 0.05; done
alive "$ff" && { kill -KILL "$ff"; fail "kill -9: ffmpeg ($ff) outlived softcontact"; }
rm -f "$w"/.killed.partial-*
# The same with an encoder that does not stop on EOF (a stand-in on PATH that sleeps): only the
# parent-death signal can end it, so this one tells the two apart.
mkdir -p "$w/fakebin"
printf '#!/bin/sh\necho $$ > "%s/fake.pid"\nexec sleep 30\n' "$w" > "$w/fakebin/ffmpeg"
chmod +x "$w/fakebin/ffmpeg"
PATH="$w/fakebin:$PATH" "$sc" run "$fig6" --frames 100 --no-images --video "$w/fake.mp4" --out "$w/fake" -q 2>/dev/null &
pid=$!
for _ in $(seq 200); do [ -s "$w/fake.pid" ] && break; sleep 0.05; done
[ -s "$w/fake.pid" ] || fail "kill -9: the stand-in encoder did not start"
ff=$(cat "$w/fake.pid")
kill -KILL "$pid"; wait "$pid" 2>/dev/null || true
for _ in $(seq 40); do alive "$ff" || break; sleep 0.05; done
alive "$ff" && { kill -KILL "$ff"; fail "kill -9: the encoder ($ff) outlived softcontact"; }
rm -f "$w"/.fake.partial-*

# Bad input: one line, exit 2, no output folder.
expect2() {
  local name=$1; shift
  set +e; err=$("$@" 2>&1 >/dev/null); code=$?; set -e
  [ "$code" = 2 ] || fail "$name: expected exit 2, got $code ($err)"
  [ "$(printf '%s\n' "$err" | wc -l)" = 1 ] || fail "$name: expected one line, got: $err"
  printf '%s\n' "$err"
}
out=$(expect2 "no ffmpeg" env PATH=/nonexistent "$sc" run "$fig6" --frames 2 --video "$w/e.mp4" --out "$w/e")
[[ "$out" == *"ffmpeg not found"* ]] || fail "no ffmpeg: $out"
[ -e "$w/e" ] && fail "no ffmpeg: the output folder was created"
out=$(expect2 "extension" "$sc" run "$fig6" --frames 2 --video "$w/e.avi" --out "$w/e")
[[ "$out" == *"expected a file ending in .mp4, .webm or .gif"* ]] || fail "extension: $out"
out=$(expect2 "folder" "$sc" run "$fig6" --frames 2 --video "$w/none/e.mp4" --out "$w/e")
[[ "$out" == *"does not exist"* ]] || fail "folder: $out"
echo "video: mp4, webm, gif read back by ffprobe; a full disk and bad input refused"
