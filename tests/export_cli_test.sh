#!/usr/bin/env bash
# groundcal export: a refined mount (and one frame's pose) written in every format and read back
# by the tool that owns it: PyYAML for ros and camera_info, Python's xml.etree and urdfdom's
# check_urdf for urdf, json for json (OpenCV's FileStorage in export_test); the formats agree
# with each other on where a ground point lands in the camera and a camera point on the ground
# (1e-12), --base-link moves base_link, --camera-frame names the child, --dataset gives the
# camera's X; camera_info read back by --camera writes the same bytes again, and detect,
# calibrate and track read it as their --camera. Bad usage: exit 2
# with a message, and nothing written (an existing output keeps what it held).
# Arguments: <groundcal cli> <source dir> <build dir>.
set -euo pipefail
cli=$1
src=$2
# shellcheck source=../tests/shell_check.sh
source "$src/tests/shell_check.sh"
run() {
  local name=$1; shift
  set +e
  "$cli" "$@" >"$work/$name.out" 2>"$work/$name.err"
  code=$?
  set -e
}
d=$work/road.json
cp "$src/datasets/examples/undulating_road.json" "$d"
"$cli" refine --dataset "$d" --model mount --out "$work/r.json" 2>/dev/null
"$cli" solve --dataset "$d" --out "$work/cf.json" 2>/dev/null

base=-1.25,0.1,0.35
# The mount refined without --heading-sigma and --lateral-sigma holds yaw and lateral at their
# seed: not exported as if measured (exit 2, naming them and how to observe them), nothing
# written; --allow-unobserved writes them, listed as unobservable.
for format in ros urdf opencv json; do
  run "held_$format" export --result "$work/r.json" --format "$format" --out "$work/held.$format" \
    --dataset "$d"
  check "$format: a held yaw and lateral refused, exit 2 ($code)" \
    '[ $code -eq 2 ] && grep -qF "$work/r.json: the mount'"'"'s yaw and lateral are not observed (held at their seed" "$work/held_$format.err" && grep -qF -- "--heading-sigma" "$work/held_$format.err" && grep -qF -- "--lateral-sigma" "$work/held_$format.err" && grep -qF -- "give --allow-unobserved" "$work/held_$format.err" && [ ! -e "$work/held.$format" ]'
done
allow=--allow-unobserved
run ros export --result "$work/r.json" --format ros --out "$work/tf.yaml" --dataset "$d" \
  --base-link "$base" --camera-frame front_camera_optical "$allow"
check "ros: exit 0 ($code)" '[ $code -eq 0 ]'
run urdf export --result "$work/r.json" --format urdf --out "$work/cam.urdf" --dataset "$d" \
  --base-link "$base" --camera-frame front_camera_optical "$allow"
check "urdf: exit 0 ($code)" '[ $code -eq 0 ]'
check "urdf --allow-unobserved: the comment names the held numbers" \
  'grep -qF "unobservable (held at their seed): yaw lateral" "$work/cam.urdf" && grep -qF "yaw: not observed" "$work/cam.urdf"'
run json export --result "$work/r.json" --format json --out "$work/e.json" --dataset "$d" "$allow"
check "json: exit 0 ($code)" '[ $code -eq 0 ]'
run opencv export --result "$work/r.json" --format opencv --out "$work/cv.yml" --dataset "$d" \
  "$allow"
check "opencv: exit 0 ($code)" '[ $code -eq 0 ]'
check "opencv: cv::FileStorage's YAML with the 4x4 node ground_from_camera" \
  'head -1 "$work/cv.yml" | grep -qx "%YAML:1.0" && grep -q "^ground_from_camera: !!opencv-matrix" "$work/cv.yml" && grep -q "^rvec: " "$work/cv.yml" && grep -q "^sigma:" "$work/cv.yml"'
run frame export --result "$work/r.json" --format urdf --out "$work/frame.urdf" --frame 000010
check "urdf --frame 000010: exit 0 ($code)" '[ $code -eq 0 ]'
run frame_json export --result "$work/r.json" --format json --out "$work/frame.json" --frame 000010
check "json --frame 000010: exit 0 ($code)" '[ $code -eq 0 ]'

/usr/bin/python3 - "$work" "$base" > "$work/read.check" <<'PY'
import json, math, shlex, sys
import xml.etree.ElementTree as ET
import yaml
work, base = sys.argv[1], [float(v) for v in sys.argv[2].split(',')]
ds = json.load(open(work + '/road.json'))
e = json.load(open(work + '/e.json'))
M, Minv = e['ground_from_camera'], e['camera_from_ground']
R = [row[:3] for row in M[:3]]
t = [row[3] for row in M[:3]]
def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))]
            for i in range(len(a))]
identity = mul(M, Minv)
print('json inverse', max(abs(identity[i][j] - (i == j)) for i in range(4) for j in range(4)) < 1e-15)
print('json x', t[0] == ds['camera_position']['x'] == e['pose']['x'])
print('json pose_of', e['pose_of'])
def quaternion_matrix(x, y, z, w):
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
def rpy_matrix(r, p, y):
    rz = [[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]]
    ry = [[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]]
    rx = [[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]]
    return mul(rz, mul(ry, rx))
def to_camera(R, t, g):  # a point of base_link's frame into the camera: R^T (g - t)
    return [sum(R[k][i] * (g[k] - t[k]) for k in range(3)) for i in range(3)]
def to_parent(R, t, c):
    return [sum(R[i][k] * c[k] for k in range(3)) + t[i] for i in range(3)]
ground = [(6.0, 1.5, 0.0), (15.0, -2.0, 0.0)]
camera = [(0.3, -0.2, 5.0)]
def agree(name, R2, t2, shift):
    # The same points as the JSON's ground frame transform, base_link moved by `shift`.
    worst = 0.0
    for g in ground:
        a = to_camera(R, t, g)
        b = to_camera(R2, t2, [g[i] - shift[i] for i in range(3)])
        worst = max(worst, max(abs(a[i] - b[i]) for i in range(3)))
    for c in camera:
        a = to_parent(R, t, c)
        b = [v + shift[i] for i, v in enumerate(to_parent(R2, t2, c))]
        worst = max(worst, max(abs(a[i] - b[i]) for i in range(3)))
    print(name, 'agrees', worst < 1e-12)
ros = yaml.safe_load(open(work + '/tf.yaml'))
print('ros frames', ros['header']['frame_id'], ros['child_frame_id'])
tr, q = ros['transform']['translation'], ros['transform']['rotation']
print('ros w', q['w'] >= 0)
agree('ros', quaternion_matrix(q['x'], q['y'], q['z'], q['w']), [tr['x'], tr['y'], tr['z']], base)
args = shlex.split(ros['static_transform_publisher'])
named = dict(zip(args[4::2], args[5::2]))
print('command', ' '.join(args[:4]), named['--frame-id'], named['--child-frame-id'])
agree('command', quaternion_matrix(*(float(named['--q' + k]) for k in 'xyzw')),
      [float(named['--' + k]) for k in 'xyz'], base)
print('ros base_link', ros['groundcal']['base_link_in_ground'] == base)
sig, held = ros['groundcal']['sigma'], ros['groundcal']['unobservable']
print('ros sigma', held == ['yaw', 'lateral'] and sorted(sig) == sorted(['yaw', 'pitch', 'roll', 'height', 'lateral']) and all(math.isnan(sig[k]) == (k in held) for k in sig) and all(sig[k] > 0 for k in sig if k not in held))
print('json sigma', [k for k in e['sigma'] if e['sigma'][k] is None] == ['yaw', 'lateral'])
robot = ET.parse(work + '/cam.urdf').getroot()
joint = robot.find('joint')
print('urdf frames', joint.find('parent').get('link'), joint.find('child').get('link'), joint.get('type'))
origin = joint.find('origin')
agree('urdf', rpy_matrix(*map(float, origin.get('rpy').split())),
      [float(v) for v in origin.get('xyz').split()], base)
frame = ET.parse(work + '/frame.urdf').getroot().find('joint').find('origin')
fe = json.load(open(work + '/frame.json'))
Rf = [row[:3] for row in fe['ground_from_camera'][:3]]
print('frame pose_of', fe['pose_of'])
print('frame differs', frame.get('xyz') != origin.get('xyz'))
R, t = Rf, [row[3] for row in fe['ground_from_camera'][:3]]
agree('frame', rpy_matrix(*map(float, frame.get('rpy').split())),
      [float(v) for v in frame.get('xyz').split()], [0.0, 0.0, 0.0])
PY
has() { grep -qxF -- "$1" "$work/read.check"; }
check "json: the two matrices are each other's inverse" 'has "json inverse True"'
check "json: --dataset's camera_position.x is the camera's X" 'has "json x True"'
check "json: the mount" 'has "json pose_of mount"'
check "ros: base_link -> --camera-frame" 'has "ros frames base_link front_camera_optical"'
check "ros: w >= 0" 'has "ros w True"'
check "ros: the transform agrees with json's, base_link moved" 'has "ros agrees True"'
check "ros: the ROS 2 command line, named arguments" 'has "command ros2 run tf2_ros static_transform_publisher base_link front_camera_optical"'
check "ros: the command line agrees" 'has "command agrees True"'
check "ros: base_link_in_ground" 'has "ros base_link True"'
check "ros: sigma of the observable numbers, .nan for the held ones" 'has "ros sigma True"'
check "json: sigma null for the held numbers" 'has "json sigma True"'
check "urdf: a fixed joint base_link -> --camera-frame" 'has "urdf frames base_link front_camera_optical fixed"'
check "urdf: its origin agrees with json's" 'has "urdf agrees True"'
check "--frame: that frame's pose" 'has "frame pose_of frame 000010" && has "frame differs True" && has "frame agrees True"'
# urdfdom's own parser (liburdfdom-tools, installed by scripts/setup).
check "urdf: check_urdf is installed (scripts/setup)" 'command -v check_urdf >/dev/null'
if command -v check_urdf >/dev/null; then
  set +e
  check_urdf "$work/cam.urdf" >"$work/check_urdf.out" 2>&1
  urdf_code=$?
  set -e
  check "urdf: check_urdf parses it ($urdf_code)" \
    '[ $urdf_code -eq 0 ] && grep -q "root Link: base_link has 1 child" "$work/check_urdf.out" && grep -q "child(1):  front_camera_optical" "$work/check_urdf.out"'
fi

# camera_info: from the dataset's camera; read back through --camera, the same bytes again.
run ci export --result "$work/r.json" --format camera_info --out "$work/ci.yaml" --dataset "$d" \
  --camera-name front
check "camera_info: exit 0 ($code)" '[ $code -eq 0 ]'
check "camera_info: ROS's keys in camera_calibration_parsers' order" \
  '[ "$(grep -o "^[a-z_]*:" "$work/ci.yaml" | tr -d "\n")" = "image_width:image_height:camera_name:camera_matrix:distortion_model:distortion_coefficients:rectification_matrix:projection_matrix:" ]'
run ci2 export --result "$work/r.json" --format camera_info --out "$work/ci2.yaml" \
  --camera "$work/ci.yaml" --camera-name front
check "camera_info: read back by --camera, written again byte for byte ($code)" \
  '[ $code -eq 0 ] && cmp -s "$work/ci.yaml" "$work/ci2.yaml"'
/usr/bin/python3 - "$work/ci.yaml" "$d" > "$work/ci.check" <<'PY'
import json, sys, yaml
c = yaml.safe_load(open(sys.argv[1]))
cam = json.load(open(sys.argv[2]))['camera']
k = c['camera_matrix']['data']
print('same', [k[0], k[4], k[2], k[5]] == [cam['fx'], cam['fy'], cam['cx'], cam['cy']] and
      c['distortion_coefficients']['data'][:len(cam['distortion'])] == cam['distortion'] and
      (c['image_width'], c['image_height']) == (cam['width'], cam['height']) and
      c['camera_name'] == 'front' and c['distortion_model'] == 'plumb_bob')
PY
check "camera_info: PyYAML reads the dataset's camera" 'grep -qx "same True" "$work/ci.check"'
# Every verb with --camera reads it (ReadCameraFile): an image of another size is refused naming
# the camera_info's size, one of its size goes through to detection (a flat image: refused, exit 1).
board="$src/tests/data/targets/opencv-left-chessboard.json"
pgm() {
  { printf 'P5\n%d %d\n255\n' "$2" "$3"; head -c $(($2 * $3)) /dev/zero | tr '\0' '\200'; } >"$1"
}
pgm "$work/flat.pgm" 1280 720
pgm "$work/small.pgm" 640 480
for verb in detect calibrate track; do
  dest=$work/$verb-out
  [ "$verb" = track ] && dest=$work/$verb-out.jsonl
  run "cam_$verb" "$verb" --images "$work/small.pgm" --camera "$work/ci.yaml" --target "$board" \
    --out "$dest" --quiet
  check "$verb --camera camera_info: its size read (exit $code)" \
    '[ $code -eq 2 ] && grep -qF "the camera'"'"'s ($work/ci.yaml) is 1280x720" "$work/cam_$verb.err"'
  run "flat_$verb" "$verb" --images "$work/flat.pgm" --camera "$work/ci.yaml" --target "$board" \
    --out "$dest" --quiet
  check "$verb --camera camera_info: an image of its size is detected in (exit $code)" \
    '[ $code -ne 2 ] && [ $code -ne 3 ]'
done

# Bad usage: exit 2 naming the problem; nothing written.
echo "keep" > "$work/kept"
cp "$work/kept" "$work/kept.orig"
bad() {  # $1: what the message must contain, then the arguments (--out is $work/kept)
  local what=$1; shift
  run bad export "$@"
  check "export $* -> exit 2 naming '$what' (got $code: $(grep -v '^I' "$work/bad.err" | head -1))" \
    '[ $code -eq 2 ] && grep -qF -- "$what" "$work/bad.err" && cmp -s "$work/kept" "$work/kept.orig"'
}
r=$work/r.json
out=(--out "$work/kept")
bad "the result has no mount" --result "$work/cf.json" --format ros "${out[@]}"
bad "give --frame ID" --result "$work/cf.json" --format urdf "${out[@]}"
bad "no frame \"nope\"" --result "$r" --format ros --frame nope "${out[@]}"
bad "is not one of ros, urdf, opencv, json, camera_info" --result "$r" --format sdf "${out[@]}"
bad "--format is required" --result "$r" "${out[@]}"
bad "--result is required" --format ros "${out[@]}"
bad "--base-link '1,2': give three numbers" --result "$r" --format ros --base-link 1,2 "${out[@]}"
bad "--base-link: 'a' is not a number" --result "$r" --format ros --base-link 1,a,2 "${out[@]}"
bad "must be finite" --result "$r" --format urdf --base-link 1,inf,2 "${out[@]}"
bad "--camera-frame \"my cam\"" --result "$r" --format ros --camera-frame "my cam" "${out[@]}"
bad "--base-link applies to --format ros or urdf" --result "$r" --format json --base-link 1,2,3 "${out[@]}"
bad "--frame applies to" --result "$r" --format camera_info --frame 000010 --dataset "$d" "${out[@]}"
bad "give one of --camera CAM or --dataset D" --result "$r" --format camera_info "${out[@]}"
bad "refusing to write over an input" --result "$r" --format json --out "$r"
check "the result is untouched" '"$cli" evaluate --dataset "$d" --result "$r" >/dev/null 2>&1'
bad "unknown flag --bogus" --result "$r" --format json --bogus "${out[@]}"
bad "--allow-unobserved applies to --format ros, urdf, opencv or json" --result "$r" \
  --format camera_info --dataset "$d" --allow-unobserved "${out[@]}"
# Implausible poses (issue #27: each was exported with exit 0): refused by the result reader,
# naming the file and the JSON path.
implausible() {  # $1: name, $2: Python statement on the result `j`, $3: the message's path part
  /usr/bin/python3 - "$r" "$work/$1.json" "$2" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
exec(sys.argv[3])
json.dump(j, open(sys.argv[2], 'w'))
PY
  bad "$work/$1.json: $3" --result "$work/$1.json" --format urdf --allow-unobserved "${out[@]}"
}
implausible height_negative "j['mount']['height'] = -1" "mount.height: must be > 0, got -1.0"
implausible height_zero "j['mount']['height'] = 0" "mount.height: must be > 0, got 0.0"
implausible height_huge "j['mount']['height'] = 1e300" "mount.height: a ground length of 1e+300 m"
implausible pitch_200 "j['mount']['pitch'] = 200" "mount.pitch: must be within [-90.0, 90.0] deg"
implausible yaw_huge "j['mount']['yaw'] = 1e308" "mount.yaw: must be within [-360.0, 360.0] deg"
implausible frame_lateral "j['frames'][0]['pose']['lateral'] = 1e300" \
  "frames[0].pose.lateral: a ground length of 1e+300 m"
implausible frame_x "j['frames'][0]['pose']['x'] = 1e16" "frames[0].pose.x: a ground length of 1e+16 m"
run nothing export --result "$r" --format json --frame nope --out "$work/new.json"
check "a refused export writes no file" '[ $code -eq 2 ] && [ ! -e "$work/new.json" ]'
finish export_cli_test
