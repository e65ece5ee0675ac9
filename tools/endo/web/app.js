// The page of `endo serve` (docs/serve.md): a three.js view of the robot the server computes,
// controls that call its JSON API, and the live state from its event stream. Every number
// drawn comes from the server (FK, model, IK run in the host library); this file only draws.
/* global THREE */
'use strict';

const $ = (id) => document.getElementById(id);
const COLORS = { commanded: 0x4aa3ff, predicted: 0xff8c3a, live: 0x5fd35f };
const SEGMENT_TENDON_COLORS = [0xe6e6e6, 0xd9c84a, 0xd66bd6, 0x6bd6c8, 0xc86b6b, 0x8b8bff];

let robot = null;      // GET /api/robot
let lastShape = null;  // last POST /api/pose answer
let lastState = null;  // last event

async function api(method, path, body) {
  const options = { method, headers: { 'Content-Type': 'application/json' } };
  if (body !== undefined) options.body = JSON.stringify(body);
  const res = await fetch(path, options);
  const json = await res.json();
  if (!res.ok) throw new Error(json.error || res.statusText);
  return json;
}

function showMessage(text) {
  $('message').textContent = text || '';
}

// ---- 3D scene: Z up, millimetres ----------------------------------------------------------
const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2026);
const camera = new THREE.PerspectiveCamera(40, 1, 1, 5000);
camera.up.set(0, 0, 1);
const controls = new THREE.OrbitControls(camera, canvas);
controls.target.set(0, 0, 75);
scene.add(new THREE.AmbientLight(0xffffff, 0.55));
const sun = new THREE.DirectionalLight(0xffffff, 0.7);
sun.position.set(200, -300, 400);
scene.add(sun);

const groups = { commanded: new THREE.Group(), predicted: new THREE.Group(), live: new THREE.Group() };
Object.values(groups).forEach((g) => scene.add(g));

function textSprite(text, size) {
  const c = document.createElement('canvas');
  c.width = 128;
  c.height = 64;
  const ctx = c.getContext('2d');
  ctx.fillStyle = '#c3cad6';
  ctx.font = 'bold 34px sans-serif';
  ctx.textAlign = 'center';
  ctx.fillText(text, 64, 40);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
  sprite.scale.set(size, size / 2, 1);
  return sprite;
}

function buildEnvironment(extent) {
  const step = extent > 200 ? 50 : 25;
  const half = Math.ceil(extent / step) * step;
  const grid = new THREE.GridHelper(2 * half, (2 * half) / step, 0x555c68, 0x363b44);
  grid.rotation.x = Math.PI / 2;  // GridHelper lies in X-Z: turn it into the base plane X-Y
  scene.add(grid);
  const plane = new THREE.Mesh(new THREE.CircleGeometry(half * 0.35, 48),
    new THREE.MeshBasicMaterial({ color: 0x4b5263, transparent: true, opacity: 0.35, side: THREE.DoubleSide }));
  scene.add(plane);
  for (let v = -half; v <= half; v += step) {
    if (v === 0) continue;
    const sx = textSprite(`${v}`, step * 0.9);
    sx.position.set(v, -half - step * 0.3, 0);
    scene.add(sx);
    const sy = textSprite(`${v}`, step * 0.9);
    sy.position.set(-half - step * 0.3, v, 0);
    scene.add(sy);
  }
  for (let z = step; z <= extent * 1.2; z += step) {
    const sz = textSprite(`z ${z}`, step * 0.7);
    sz.position.set(-half, -half, z);
    scene.add(sz);
  }
  const xl = textSprite('x mm', step);
  xl.position.set(half + step * 0.6, 0, 0);
  scene.add(xl);
  const yl = textSprite('y mm', step);
  yl.position.set(0, half + step * 0.6, 0);
  scene.add(yl);
  scene.add(new THREE.AxesHelper(step));
}

function clearGroup(group) {
  while (group.children.length) {
    const child = group.children.pop();
    if (child.geometry) child.geometry.dispose();
    if (child.material) child.material.dispose();
  }
}

function line(points, color, width, dashed) {
  const geometry = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(p[0], p[1], p[2])));
  const material = dashed
    ? new THREE.LineDashedMaterial({ color, dashSize: 3, gapSize: 2, linewidth: width })
    : new THREE.LineBasicMaterial({ color, linewidth: width });
  const l = new THREE.Line(geometry, material);
  if (dashed) l.computeLineDistances();
  return l;
}

// A disc: a cylinder whose top face is the disc frame the server sent.
function discMesh(disc, color, opacity, wireframe) {
  const seg = robot.segments[disc.segment];
  const radius = (seg.disc_diameter_mm || 15) / 2;
  const h = seg.disc_height_mm;
  const geometry = new THREE.CylinderGeometry(radius, radius, h, 32);
  geometry.rotateX(Math.PI / 2);  // cylinder axis Y -> disc axis Z
  geometry.translate(0, 0, -h / 2);
  const material = new THREE.MeshLambertMaterial({ color, transparent: opacity < 1, opacity, wireframe, depthWrite: opacity >= 1 });
  const mesh = new THREE.Mesh(geometry, material);
  const r = disc.rotation;
  const p = disc.position_mm;
  const m = new THREE.Matrix4();
  m.set(r[0][0], r[0][1], r[0][2], p[0], r[1][0], r[1][1], r[1][2], p[1], r[2][0], r[2][1], r[2][2], p[2], 0, 0, 0, 1);
  mesh.matrixAutoUpdate = false;
  mesh.matrix.copy(m);
  return mesh;
}

function gripperMesh(tip, angleDeg, color) {
  const g = new THREE.Group();
  const jaw = new THREE.BoxGeometry(1.5, 2.5, 10);
  jaw.translate(0, 0, 5);
  const open = THREE.MathUtils ? THREE.MathUtils.degToRad(25 * (1 - angleDeg / 90)) : 0.3;
  [-1, 1].forEach((side) => {
    const j = new THREE.Mesh(jaw, new THREE.MeshLambertMaterial({ color }));
    j.position.x = side * 2;
    j.rotation.y = side * open;
    g.add(j);
  });
  const r = tip.rotation;
  const p = tip.position_mm;
  g.matrixAutoUpdate = false;
  g.matrix.set(r[0][0], r[0][1], r[0][2], p[0], r[1][0], r[1][1], r[1][2], p[1], r[2][0], r[2][1], r[2][2], p[2], 0, 0, 0, 1);
  return g;
}

function drawShape(group, shape, color, opacity, wireframe) {
  clearGroup(group);
  if (!shape || !shape.discs) return;
  shape.discs.forEach((d) => group.add(discMesh(d, color, opacity, wireframe)));
  group.add(line(shape.arc_mm || shape.backbone_mm, color, 2, wireframe));
  // Every tendon, coloured by the segment it ends at (discs are see-through to show them).
  shape.tendons.forEach((t) => group.add(line(t.path_mm, SEGMENT_TENDON_COLORS[t.segment % SEGMENT_TENDON_COLORS.length], 1, wireframe)));
  if (robot.gripper && lastState && lastState.gripper) group.add(gripperMesh(shape.tip, lastState.gripper.angle_deg, color));
}

function drawLive(state) {
  clearGroup(groups.live);
  if (!state.live) return;
  groups.live.add(line(state.live.backbone_mm, COLORS.live, 3, false));
  const ball = new THREE.Mesh(new THREE.SphereGeometry(1.5, 12, 12), new THREE.MeshBasicMaterial({ color: COLORS.live }));
  ball.position.fromArray(state.live.tip_mm);
  groups.live.add(ball);
}

// The four views of the paper's workspace figure: (a) Y-Z, (b) X-Z, (c) X-Y, (d) ISO.
function setView(name) {
  const d = (robot ? robot.spine_length_mm : 150) * 2.6;
  const t = controls.target;
  const views = { yz: [d, 0, 0], xz: [0, -d, 0], xy: [0, 0, d], iso: [d * 0.6, -d * 0.6, d * 0.5] };
  const v = views[name];
  camera.position.set(t.x + v[0], t.y + v[1], t.z + v[2]);
  camera.up.set(0, name === 'xy' ? 1 : 0, name === 'xy' ? 0 : 1);
  controls.update();
}
document.querySelectorAll('#views button').forEach((b) => b.addEventListener('click', () => setView(b.dataset.view)));

// ---- the draggable tip target ---------------------------------------------------------------
const target = new THREE.Mesh(new THREE.SphereGeometry(3, 16, 16), new THREE.MeshBasicMaterial({ color: 0xffd400 }));
scene.add(target);
const raycaster = new THREE.Raycaster();
let dragging = false;
const dragPlane = new THREE.Plane();
function pointerRay(event) {
  const rect = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((event.clientX - rect.left) / rect.width) * 2 - 1, -((event.clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
}
canvas.addEventListener('pointerdown', (e) => {
  if (!e.ctrlKey) return;
  pointerRay(e);
  if (raycaster.intersectObject(target).length) {
    dragging = true;
    controls.enabled = false;
    const normal = new THREE.Vector3();
    camera.getWorldDirection(normal);
    dragPlane.setFromNormalAndCoplanarPoint(normal, target.position);
  }
});
canvas.addEventListener('pointermove', (e) => {
  if (!dragging) return;
  pointerRay(e);
  const p = new THREE.Vector3();
  if (raycaster.ray.intersectPlane(dragPlane, p)) setTarget([p.x, p.y, p.z], false);
});
window.addEventListener('pointerup', () => {
  if (!dragging) return;
  dragging = false;
  controls.enabled = true;
  solveIk($('live').checked);
});
function setTarget(p, fromInputs) {
  target.position.set(p[0], p[1], p[2]);
  if (!fromInputs) {
    $('tx').value = p[0].toFixed(1);
    $('ty').value = p[1].toFixed(1);
    $('tz').value = p[2].toFixed(1);
  }
}
['tx', 'ty', 'tz'].forEach((id) => $(id).addEventListener('change', () => setTarget(targetInputs(), true)));
function targetInputs() {
  return [Number($('tx').value), Number($('ty').value), Number($('tz').value)];
}

// ---- controls -------------------------------------------------------------------------------
function buildSliders() {
  const box = $('sliders');
  box.innerHTML = '';
  robot.segments.forEach((s, i) => {
    const div = document.createElement('div');
    div.className = 'seg';
    div.innerHTML = `<b>segment ${i}</b><br>
      &theta;1 <input type="range" id="t1-${i}" min="-180" max="180" step="1" value="0"> <span id="t1v-${i}">0</span>&deg;<br>
      &theta;2 <input type="range" id="t2-${i}" min="0" max="${s.max_bend_deg.toFixed(2)}" step="0.5" value="0"> <span id="t2v-${i}">0</span>&deg;`;
    box.appendChild(div);
  });
  robot.segments.forEach((s, i) => {
    ['t1', 't2'].forEach((k) => $(`${k}-${i}`).addEventListener('input', () => {
      $(`${k}v-${i}`).textContent = $(`${k}-${i}`).value;
      schedulePose();
    }));
  });
}

function sliderPose() {
  return {
    theta1_deg: robot.segments.map((s, i) => Number($(`t1-${i}`).value)),
    theta2_deg: robot.segments.map((s, i) => Number($(`t2-${i}`).value)),
  };
}

function setSliders(pose) {
  pose.theta1_deg.forEach((v, i) => {
    const w = ((v + 180) % 360 + 360) % 360 - 180;  // the slider spans -180..180
    $(`t1-${i}`).value = w;
    $(`t1v-${i}`).textContent = w.toFixed(1);
  });
  pose.theta2_deg.forEach((v, i) => {
    $(`t2-${i}`).value = v;
    $(`t2v-${i}`).textContent = v.toFixed(1);
  });
}

function commonFields() {
  const f = { mapping: $('mapping').value, model: $('model').value };
  if (f.model === 'cosserat') f.gravity = $('gravity').checked;
  return f;
}

// Slider moves are sent at most every 100 ms, the last one always.
let poseTimer = null;
let posePending = false;
function schedulePose() {
  posePending = true;
  if (poseTimer) return;
  poseTimer = setTimeout(() => {
    poseTimer = null;
    if (posePending) sendPose($('live').checked);
  }, 100);
}

async function sendPose(move, extra) {
  posePending = false;
  try {
    const body = Object.assign(sliderPose(), commonFields(), { move, speed_deg_per_s: Number($('speed').value) }, extra || {});
    if (!move) delete body.speed_deg_per_s;
    showShape(await api('POST', '/api/pose', body));
    showMessage('');
  } catch (e) {
    showMessage(e.message);
  }
}

function showShape(answer) {
  lastShape = answer;
  drawShape(groups.commanded, answer.commanded, COLORS.commanded, 0.45, false);
  drawShape(groups.predicted, answer.predicted.ok ? answer.predicted : null, COLORS.predicted, 0.5, true);
  $('legend-model').textContent = answer.predicted.model + (answer.predicted.gravity ? ' + gravity' : '');
  const clamped = [];
  answer.segments.forEach((s) => s.tendons.forEach((t) => {
    if (t.limit !== 'ok') clamped.push(`ch ${t.channel} ${t.limit} (${t.servo_deg.toFixed(1)}&deg;)`);
  }));
  const offset = answer.predicted.ok ? `predicted tip ${answer.predicted.tip_offset_mm.toFixed(2)} mm from commanded` : `model: ${answer.predicted.message}`;
  $('clamps').innerHTML = `${offset}<br>` + (clamped.length ? `<span class="warn">clamped: ${clamped.join(', ')}</span>` : 'no servo clamped');
}

async function solveIk(move, extra) {
  const body = Object.assign({ to: targetInputs(), move }, commonFields(), extra || {});
  try {
    const answer = await api('POST', '/api/ik', body);
    const ik = answer.ik;
    if (ik.status !== 'ok') {
      $('ik-result').innerHTML = `<span class="warn">${ik.status}: ${ik.message}</span>`;
      if (ik.nearest_mm) setTarget(ik.nearest_mm, false);
      return null;
    }
    $('ik-result').textContent = `${ik.message} (residual ${ik.residual_mm.toFixed(3)} mm)`;
    showShape(answer);
    setSliders(answer.pose);
    showMessage('');
    return answer;
  } catch (e) {
    showMessage(e.message);
    return null;
  }
}

$('send').addEventListener('click', () => sendPose(true));
$('ik-preview').addEventListener('click', () => solveIk(false));
$('ik-move').addEventListener('click', () => solveIk(true));
$('stop').addEventListener('click', () => stop());
$('relax').addEventListener('click', () => api('POST', '/api/relax').catch((e) => showMessage(e.message)));
$('grip-open').addEventListener('click', () => api('POST', '/api/gripper', { action: 'open' }).catch((e) => showMessage(e.message)));
$('grip-close').addEventListener('click', () => api('POST', '/api/gripper', { action: 'close' }).catch((e) => showMessage(e.message)));
$('grip').addEventListener('change', () => api('POST', '/api/gripper', { angle_deg: Number($('grip').value) }).catch((e) => showMessage(e.message)));
$('speed').addEventListener('input', () => { $('speed-value').textContent = $('speed').value; });
$('speed').addEventListener('change', () => api('POST', '/api/speed', { deg_per_s: Number($('speed').value) }).catch((e) => showMessage(e.message)));
// The workspace of the paper's exploration as a point cloud, for the selected model/mapping.
const workspaceGroup = new THREE.Group();
scene.add(workspaceGroup);
async function showWorkspace() {
  clearGroup(workspaceGroup);
  if (!$('workspace').checked) return;
  try {
    const w = await api('GET', `/api/workspace?model=${$('model').value}&mapping=${$('mapping').value}`);
    const geometry = new THREE.BufferGeometry().setFromPoints(w.points_mm.map((p) => new THREE.Vector3(p[0], p[1], p[2])));
    workspaceGroup.add(new THREE.Points(geometry, new THREE.PointsMaterial({ color: 0x9a7bff, size: 2 })));
  } catch (e) {
    showMessage(e.message);
  }
}
$('workspace').addEventListener('change', showWorkspace);
['mapping', 'model'].forEach((id) => $(id).addEventListener('change', showWorkspace));
['mapping', 'model', 'gravity'].forEach((id) => $(id).addEventListener('change', () => sendPose(false)));

function stop() {
  return api('POST', '/api/stop').catch((e) => showMessage(e.message));
}

// ---- teleoperation: keyboard and gamepad, bounded steps at a fixed rate --------------------
const TELEOP_HZ = 10;
const STEP_MM = 2;  // per tick: 20 mm/s at most along each axis
const keys = new Set();
let teleopActive = false;
let teleopBusy = false;
window.addEventListener('keydown', (e) => {
  if (e.target.tagName === 'INPUT' && e.target.type === 'number') return;
  if (e.code === 'Space') {
    e.preventDefault();
    stop();
    return;
  }
  keys.add(e.key);
  if (e.key.startsWith('Arrow') || e.key.startsWith('Page')) e.preventDefault();
});
window.addEventListener('keyup', (e) => {
  keys.delete(e.key);
  if (e.key === 'Shift' && teleopActive) {
    teleopActive = false;  // dead-man released: the robot stops where it is
    stop();
  }
});
window.addEventListener('blur', () => {
  keys.clear();
  if (teleopActive) {
    teleopActive = false;
    stop();
  }
});

function gamepadInput() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  for (const pad of pads) {
    if (!pad) continue;
    const dead = (v) => (Math.abs(v) < 0.15 ? 0 : v);
    return { held: pad.buttons[5] && pad.buttons[5].pressed, d: [dead(pad.axes[0]), -dead(pad.axes[1]), -dead(pad.axes[3] || 0)] };
  }
  return null;
}

setInterval(async () => {
  const pad = gamepadInput();
  const held = keys.has('Shift') || (pad && pad.held);
  if (!held) {
    if (teleopActive && !keys.has('Shift')) {
      teleopActive = false;
      stop();
    }
    return;
  }
  let d = [0, 0, 0];
  if (keys.has('ArrowRight')) d[0] += 1;
  if (keys.has('ArrowLeft')) d[0] -= 1;
  if (keys.has('ArrowUp')) d[1] += 1;
  if (keys.has('ArrowDown')) d[1] -= 1;
  if (keys.has('PageUp')) d[2] += 1;
  if (keys.has('PageDown')) d[2] -= 1;
  if (pad && pad.held) d = d.map((v, i) => v + pad.d[i]);
  d = d.map((v) => Math.max(-1, Math.min(1, v)) * STEP_MM);
  if (teleopBusy || (d[0] === 0 && d[1] === 0 && d[2] === 0)) return;
  teleopActive = true;
  teleopBusy = true;
  const t = targetInputs();
  setTarget([t[0] + d[0], t[1] + d[1], t[2] + d[2]], false);
  await solveIk(true, { teleop: true });
  teleopBusy = false;
}, 1000 / TELEOP_HZ);

// ---- status, plots ---------------------------------------------------------------------------
const history = [];  // {t, servos: [...], tip: [x, y, z]}
function plot(canvasId, series, colors) {
  const c = $(canvasId);
  const ctx = c.getContext('2d');
  ctx.clearRect(0, 0, c.width, c.height);
  if (history.length < 2) return;
  let lo = Infinity;
  let hi = -Infinity;
  series.forEach((get) => history.forEach((h) => { const v = get(h); if (v !== undefined) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }));
  if (!(hi > lo)) { hi = lo + 1; }
  const t0 = history[0].t;
  const span = Math.max(1, history[history.length - 1].t - t0);
  series.forEach((get, s) => {
    ctx.strokeStyle = colors[s % colors.length];
    ctx.beginPath();
    history.forEach((h, i) => {
      const x = ((h.t - t0) / span) * c.width;
      const y = c.height - 4 - ((get(h) - lo) / (hi - lo)) * (c.height - 8);
      if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
    });
    ctx.stroke();
  });
  ctx.fillStyle = '#9aa3b2';
  ctx.fillText(hi.toFixed(1), 2, 10);
  ctx.fillText(lo.toFixed(1), 2, c.height - 2);
}

function showState(s) {
  lastState = s;
  const set = (id, text, cls) => { $(id).textContent = text; $(id).className = cls || ''; };
  set('st-connected', s.connected ? 'connected' : 'disconnected', s.connected ? 'good' : 'bad');
  $('st-mode').textContent = s.mode === 'device' ? `(device ${s.port || ''})` : '(simulated)';
  set('st-state', s.state, s.state === 'moving' ? 'warn' : '');
  $('st-move').textContent = s.move_ms > 0 ? `${Math.round(s.move_ms)} ms left` : '';
  set('st-clamped', `${s.clamped}`, s.clamped > 0 ? 'warn' : '');
  set('st-i2c', `${s.i2c_errors}`, s.i2c_errors > 0 ? 'bad' : '');
  set('st-watchdog', `${s.watchdog}${s.watchdog_tripped ? ' TRIPPED' : ''}`, s.watchdog_tripped ? 'bad' : '');
  set('st-teleop', s.teleop ? 'driving' : 'off', s.teleop ? 'warn' : '');
  $('st-error').textContent = s.error || '';
  $('servos').innerHTML = '<tr><td>ch</td><td>angle</td><td>target</td></tr>' +
    s.servos.map((v) => `<tr><td>${v.channel}</td><td>${v.angle_deg.toFixed(2)}</td><td>${v.target_deg.toFixed(2)}</td></tr>`).join('');
  drawLive(s);
  history.push({ t: performance.now() / 1000, servos: s.servos.map((v) => v.angle_deg), tip: s.live ? s.live.tip_mm : undefined });
  while (history.length && history[history.length - 1].t - history[0].t > 20) history.shift();
  plot('plot-servos', s.servos.map((v, i) => (h) => h.servos[i]), ['#4aa3ff', '#ff8c3a', '#5fd35f', '#d66bd6', '#d9c84a', '#6bd6c8']);
  plot('plot-tip', [0, 1, 2].map((i) => (h) => (h.tip ? h.tip[i] : undefined)), ['#ff6b6b', '#5fd35f', '#4aa3ff']);
}

function connectEvents() {
  const events = new EventSource('/api/events');
  events.addEventListener('state', (e) => showState(JSON.parse(e.data)));
  events.onerror = () => {
    $('st-connected').textContent = 'server unreachable';
    $('st-connected').className = 'bad';
  };
}

// ---- start --------------------------------------------------------------------------------
function resize() {
  const w = canvas.clientWidth;
  const h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
}
let frames = 0;
function animate() {
  resize();
  renderer.render(scene, camera);
  frames += 1;
  window.endoFrames = frames;  // for the headless check of the frame rate
  requestAnimationFrame(animate);
}

async function start() {
  robot = await api('GET', '/api/robot');
  document.title = `ENDO: ${robot.name}`;
  $('title').textContent = robot.name;
  $('model').value = robot.model;
  $('mapping').value = robot.default_mapping;
  if (!robot.gripper) document.querySelectorAll('#grip-open, #grip-close, #grip').forEach((e) => { e.disabled = true; });
  else { $('grip').min = Math.min(robot.gripper.open_deg, robot.gripper.closed_deg); $('grip').max = Math.max(robot.gripper.open_deg, robot.gripper.closed_deg); }
  controls.target.set(0, 0, robot.spine_length_mm / 2);
  buildEnvironment(robot.spine_length_mm);
  buildSliders();
  setTarget(targetInputs(), true);
  setView('iso');
  await sendPose(false);
  connectEvents();
  animate();
  window.endoReady = true;
}
start().catch((e) => showMessage(`cannot start: ${e.message}`));
