// The stereocell viewer: the run folder's pictures, the disparity
// recomputed from sliders, and the 3D table (cloud, objects, cube model,
// assembly) in three.js, all from the local server's API. For a live cell
// (`stereocell live --serve`) it follows the scene frame by frame instead.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';
import { PLYLoader } from 'three/addons/PLYLoader.js';

const BACKGROUND = new THREE.Color(0xf7f7f7);
const $ = (id) => document.getElementById(id);
const fileUrl = (name) =>
  '/api/files/' + name.split('/').map(encodeURIComponent).join('/');

// What the browser tests read. Live: `liveFrames` ({frame, status,
// objects: the count, null for a frame that failed}, in arrival order),
// `solids` (drawn now), `ended` (the end of input came).
window.viewer = { ready: false, errors: [], objects: 0, disparityUpdates: 0,
                  live: false, liveFrames: [], solids: 0, ended: false };

async function getJson(path) {
  const r = await fetch(path);
  if (!r.ok) throw new Error(`${path}: ${r.status}`);
  return r.json();
}

// three.js: the table frame, z up, in mm.
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(BACKGROUND);
view.prepend(renderer.domElement);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(45, 1, 1, 1e6);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
scene.add(new THREE.AmbientLight(0xffffff, 0.75));
const sun = new THREE.DirectionalLight(0xffffff, 0.9);
sun.position.set(300, -500, 900);
scene.add(sun);
const groups = { cloud: new THREE.Group(), solids: new THREE.Group(), cubes: new THREE.Group() };
Object.values(groups).forEach((g) => scene.add(g));
const labels = [];

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

function render() {
  renderer.render(scene, camera);
  const w = view.clientWidth, h = view.clientHeight;
  for (const { el, pos } of labels) {
    const v = pos.clone().project(camera);
    const visible = groups.solids.visible && v.z < 1 && Math.abs(v.x) < 1.1 && Math.abs(v.y) < 1.1;
    el.style.display = visible ? '' : 'none';
    el.style.left = `${((v.x + 1) / 2) * w}px`;
    el.style.top = `${((1 - v.y) / 2) * h}px`;
  }
}
controls.addEventListener('change', render);

async function loadPly(name) {
  const r = await fetch(fileUrl(name));
  if (!r.ok) throw new Error(`${name}: ${r.status}`);
  return new PLYLoader().parse(await r.arrayBuffer());
}

async function showCloud(files) {
  // The cleaned cloud is in the table frame like everything else here;
  // the raw cloud (left camera frame) only when there is nothing else.
  const name = files.has('clean.ply') ? 'clean.ply' : files.has('cloud.ply') ? 'cloud.ply' : null;
  if (!name) return;
  const g = await loadPly(name);
  const m = new THREE.PointsMaterial({ size: 2, vertexColors: g.hasAttribute('color') });
  if (!g.hasAttribute('color')) m.color.set(0x888888);
  groups.cloud.add(new THREE.Points(g, m));
}

async function showObjects(files) {
  const list = $('objects');
  if (files.has('stage.ply')) {
    const g = await loadPly('stage.ply');
    g.computeVertexNormals();
    const m = new THREE.MeshLambertMaterial({
      vertexColors: g.hasAttribute('color'), transparent: true, opacity: 0.55 });
    groups.solids.add(new THREE.Mesh(g, m));
  }
  if (!files.has('objects.json')) {
    list.innerHTML = '<li>no objects in this run</li>';
    return;
  }
  listObjects((await getJson(fileUrl('objects.json'))).objects || []);
}

// The objects list and their labels in the 3D view (`#i class, H mm`);
// `none`: the line shown when there are none.
function listObjects(objects, none) {
  const list = $('objects');
  list.innerHTML = '';
  for (const { el } of labels) el.remove();
  labels.length = 0;
  if (!objects.length && none) {
    const li = document.createElement('li');
    li.textContent = none;
    list.appendChild(li);
  }
  objects.forEach((o, i) => {
    const text = `#${i} ${o.class}, ${Math.round(o.height_mm)} mm`;
    const li = document.createElement('li');
    li.className = 'object';
    li.textContent = text;
    list.appendChild(li);
    const el = document.createElement('div');
    el.className = 'label';
    el.textContent = text;
    $('labels').appendChild(el);
    labels.push({ el, pos: new THREE.Vector3(o.centre_mm[0], o.centre_mm[1], o.height_mm) });
  });
  window.viewer.objects = objects.length;
}

// The cube model, or the assembly at a step when there is a plan.
const cubes = { mesh: null, model: null, plan: null, step: 0, makespan: 0, playing: false };

function levelColour(k, levels) {
  const t = levels > 1 ? k / (levels - 1) : 0;
  return new THREE.Color((60 + 195 * t) / 255, (130 + 40 * t) / 255, (230 - 190 * t) / 255);
}

function cubeMesh(count, size) {
  const g = new THREE.BoxGeometry(size * 0.92, size * 0.92, size * 0.92);
  const mesh = new THREE.InstancedMesh(g, new THREE.MeshLambertMaterial(), count);
  groups.cubes.add(mesh);
  return mesh;
}

const tmp = new THREE.Object3D();
function place(mesh, n, cell, colour, model) {
  const s = model.cube_mm;
  if (!cell) {
    tmp.scale.set(0, 0, 0);
  } else {
    tmp.scale.set(1, 1, 1);
    tmp.position.set(model.origin_mm[0] + (cell[0] + 0.5) * s,
                     model.origin_mm[1] + (cell[1] + 0.5) * s,
                     model.origin_mm[2] + (cell[2] + 0.5) * s);
  }
  tmp.updateMatrix();
  mesh.setMatrixAt(n, tmp.matrix);
  mesh.setColorAt(n, colour);
}

const MOVING = new THREE.Color(0xff6d00), SCAFFOLD = new THREE.Color(0x9e9e9e);
function showStep(t) {
  const { plan, model, mesh } = cubes;
  cubes.step = t;
  let placed = 0, moving = 0;
  const trips = plan.trips;
  for (let n = 0; n < trips.length; ++n) {
    const trip = trips[n];
    const end = trip.start + trip.path.length - 1;
    let cell = null, colour = trip.scaffold ? SCAFFOLD : levelColour(trip.target[2], model.dims[2]);
    if (!trip.removal) {
      if (t >= end) { cell = trip.target; placed += trip.scaffold ? 0 : 1; }
      else if (t >= trip.start) { cell = trip.path[t - trip.start]; colour = MOVING; moving++; }
    } else if (t < trip.start) {
      cell = null;  // still in place: drawn by its placement trip
    } else if (t <= end) {
      cell = trip.path[t - trip.start]; colour = MOVING; moving++;
    }
    place(mesh, n, cell, colour, model);
  }
  // A scaffold cube taken away is no longer drawn where it stood.
  const gone = new Set();
  for (const trip of trips) if (trip.removal && t >= trip.start) gone.add(trip.target.join());
  trips.forEach((trip, n) => {
    if (!trip.removal && trip.scaffold && gone.has(trip.target.join())) place(mesh, n, null, SCAFFOLD, model);
  });
  mesh.instanceMatrix.needsUpdate = true;
  if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
  $('step').value = t;
  $('step-text').textContent = `step ${t} of ${cubes.makespan}: ${placed} of ${plan.stats.total} placed, ${moving} moving`;
  render();
}

async function showCubes(files) {
  if (!files.has('cubes.json')) return;
  const model = await getJson(fileUrl('cubes.json'));
  cubes.model = model;
  if (files.has('plan.json')) {
    const p = await getJson(fileUrl('plan.json'));
    const trips = p.order.map((cell, n) => ({
      target: cell, path: p.paths[n], start: p.timeline[n][0],
      scaffold: p.kind[n] === 'scaffold', removal: false }));
    for (const r of p.removals) {
      trips.push({ target: r.cell, path: r.path, start: r.start, scaffold: true, removal: true });
    }
    cubes.plan = { trips, stats: p.stats };
    cubes.makespan = p.stats.makespan_steps;
    cubes.mesh = cubeMesh(trips.length, model.cube_mm);
    $('step').max = cubes.makespan;
    showStep(cubes.makespan);
  } else {
    cubes.mesh = cubeMesh(model.cubes.length, model.cube_mm);
    model.cubes.forEach((c, n) => place(cubes.mesh, n, c, levelColour(c[2], model.dims[2]), model));
  }
}

function frameAll() {
  const box = new THREE.Box3();
  for (const g of Object.values(groups)) if (g.children.length) box.expandByObject(g);
  if (!box.isEmpty()) frameBox(box);
}

function frameBox(box) {
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  controls.target.copy(centre);
  camera.position.set(centre.x + 0.2 * size, centre.y - 0.9 * size, centre.z + 0.7 * size);
  camera.near = size / 1000;
  camera.far = size * 20;
  camera.updateProjectionMatrix();
  controls.update();
}

// The matcher sliders: each change recomputes the disparity on the server.
const SLIDERS = [
  { key: 'num_disparities', min: 16, max: 256, step: 16 },
  { key: 'min_disparity', min: 0, max: 256, step: 1 },
  { key: 'p1', min: 1, max: 64, step: 1, setting: true },
  { key: 'p2', min: 8, max: 256, step: 1, setting: true },
  { key: 'uniqueness', min: 0.5, max: 1, step: 0.01, setting: true },
];

function setupSliders(info) {
  const run = info.run || {};
  const disparity = (run.stages || []).find((s) => s.stage === 'disparity');
  const current = {
    num_disparities: disparity ? disparity.summary.num_disparities : info.matcher.num_disparities,
    min_disparity: disparity ? disparity.summary.min_disparity : info.matcher.min_disparity,
    ...info.matcher.settings,
  };
  const box = $('sliders');
  for (const s of SLIDERS) {
    const row = document.createElement('div');
    row.className = 'slider';
    const value = current[s.key] ?? s.min;
    row.innerHTML = `<span>${s.key}</span><input type="range" id="slider-${s.key}" min="${s.min}"
      max="${s.max}" step="${s.step}" value="${value}"><span id="value-${s.key}">${value}</span>`;
    box.appendChild(row);
    const input = row.querySelector('input');
    input.addEventListener('input', () => { $(`value-${s.key}`).textContent = input.value; });
    input.addEventListener('change', recompute);
  }
}

let pending = Promise.resolve();
function recompute() {
  const body = { matcher: 'sgm', settings: {} };
  for (const s of SLIDERS) {
    const v = Number($(`slider-${s.key}`).value);
    if (s.setting) body.settings[s.key] = v; else body[s.key] = v;
  }
  $('matcher-text').textContent = 'matching…';
  pending = pending.then(async () => {
    const r = await fetch('/api/disparity', { method: 'POST', body: JSON.stringify(body),
      headers: { 'Content-Type': 'application/json' } });
    if (!r.ok) {
      $('matcher-text').textContent = (await r.json()).error;
      return;
    }
    const blob = await r.blob();
    const img = $('disparity');
    await new Promise((done) => { img.onload = done; img.src = URL.createObjectURL(blob); });
    $('matcher-text').textContent = `coverage ${Number(r.headers.get('X-Coverage-Pct')).toFixed(1)} %`;
    window.viewer.disparityUpdates++;
  });
  return pending;
}

function setupPlayback() {
  $('play').addEventListener('click', () => {
    if (!cubes.plan) return;
    cubes.playing = !cubes.playing;
    $('play').textContent = cubes.playing ? 'pause' : 'play';
    if (cubes.playing && cubes.step >= cubes.makespan) cubes.step = 0;
    const speed = Math.max(1, Math.round(cubes.makespan / 600));
    const tick = () => {
      if (!cubes.playing) return;
      showStep(Math.min(cubes.makespan, cubes.step + speed));
      if (cubes.step >= cubes.makespan) {
        cubes.playing = false;
        $('play').textContent = 'play';
        return;
      }
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  $('step').addEventListener('input', (e) => { if (cubes.plan) showStep(Number(e.target.value)); });
  for (const [id, group] of [['show-cloud', 'cloud'], ['show-solids', 'solids'], ['show-cubes', 'cubes']]) {
    const box = $(id);
    groups[group].visible = box.checked;
    box.addEventListener('change', () => { groups[group].visible = box.checked; render(); });
  }
}

// Counts the 3D view's pixels that are not the background (the test's
// check that something is drawn).
window.viewer.countNonBackground = () => {
  const c = renderer.domElement;
  const probe = document.createElement('canvas');
  probe.width = c.width; probe.height = c.height;
  const ctx = probe.getContext('2d');
  ctx.drawImage(c, 0, 0);
  const px = ctx.getImageData(0, 0, c.width, c.height).data;
  const bg = [BACKGROUND.r * 255, BACKGROUND.g * 255, BACKGROUND.b * 255];
  let n = 0;
  for (let i = 0; i < px.length; i += 4) {
    if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) n++;
  }
  return n;
};
// A checksum of the disparity picture as shown.
window.viewer.disparityChecksum = () => {
  const img = $('disparity');
  const probe = document.createElement('canvas');
  probe.width = img.naturalWidth; probe.height = img.naturalHeight;
  const ctx = probe.getContext('2d');
  ctx.drawImage(img, 0, 0);
  const px = ctx.getImageData(0, 0, probe.width, probe.height).data;
  let sum = 0;
  for (let i = 0; i < px.length; i += 97) sum = (sum * 31 + px[i]) % 1000000007;
  return sum;
};
window.viewer.recompute = recompute;

// The live cell: each frame's objects (its frames.jsonl line, from
// /api/live) as solids standing on the table, replacing the last frame's.
// The line has class, height and centre; the footprint's size and yaw
// come from scene.json when it is still that frame's (else a 60 mm one).
const CLASS_COLOURS = { circle: 0x1e88e5, ellipse: 0x00acc1, square: 0xe53935,
                        rectangle: 0xfb8c00, triangle: 0x43a047 };
const OTHER_COLOUR = 0x8e24aa, TABLE_COLOUR = 0xdcd7cc, DEFAULT_SIZE_MM = 60;
const live = { table: new THREE.Group(), box: new THREE.Box3(), last: null, source: null };

// The footprint as a shape around its centre, unturned, as the stage
// model has it: a box of its size, a triangle of its side, else an ellipse.
function footprint(cls, size) {
  const a = (size?.[0] ?? DEFAULT_SIZE_MM) / 2, b = (size?.[1] ?? size?.[0] ?? DEFAULT_SIZE_MM) / 2;
  const ring = [];
  if (cls === 'square' || cls === 'rectangle') {
    ring.push([a, b], [-a, b], [-a, -b], [a, -b]);
  } else if (cls === 'triangle') {
    const r = (2 * a) / Math.sqrt(3);  // circumradius
    for (let k = 0; k < 3; ++k) ring.push([r * Math.cos((2 * Math.PI * k) / 3), r * Math.sin((2 * Math.PI * k) / 3)]);
  } else {
    for (let k = 0; k < 48; ++k) ring.push([a * Math.cos((2 * Math.PI * k) / 48), b * Math.sin((2 * Math.PI * k) / 48)]);
  }
  const shape = new THREE.Shape();
  shape.moveTo(...ring[0]);
  ring.slice(1).forEach((p) => shape.lineTo(...p));
  return shape;
}

const EDGES = new THREE.LineBasicMaterial({ color: 0x263238 });
function liveSolid(o, detail) {
  const g = new THREE.ExtrudeGeometry(footprint(o.class, detail?.size_mm),
    { depth: Math.max(1, o.height_mm), bevelEnabled: false });
  const mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: CLASS_COLOURS[o.class] ?? OTHER_COLOUR }));
  mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 30), EDGES));
  mesh.position.set(o.centre_mm[0], o.centre_mm[1], 0);
  mesh.rotation.z = THREE.MathUtils.degToRad(detail?.yaw_deg ?? 0);
  return mesh;
}

function clearGroup(g) {
  for (const child of [...g.children]) {
    child.traverse((c) => {
      if (c.geometry) c.geometry.dispose();
      if (c.material && c.material !== EDGES) c.material.dispose();
    });
    g.remove(child);
  }
}

// The table: at least 600 x 600 mm around the origin, grown (and the view
// framed again) when an object stands beyond it.
function growTable(objects) {
  const box = live.box.clone();
  if (box.isEmpty()) box.set(new THREE.Vector3(-300, -300, 0), new THREE.Vector3(300, 300, 0));
  for (const o of objects) {
    const [x, y] = o.centre_mm, r = 100;
    box.expandByPoint(new THREE.Vector3(x - r, y - r, 0)).expandByPoint(new THREE.Vector3(x + r, y + r, 0));
  }
  if (live.box.equals(box)) return;
  live.box.copy(box);
  clearGroup(live.table);
  const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  const plane = new THREE.Mesh(new THREE.PlaneGeometry(size.x, size.y),
    new THREE.MeshBasicMaterial({ color: TABLE_COLOUR }));
  plane.position.set(centre.x, centre.y, 0);
  live.table.add(plane);
  const side = Math.ceil(Math.max(size.x, size.y) / 50) * 50;
  const grid = new THREE.GridHelper(side, side / 50, 0x9e9e9e, 0xc4bfb4);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(centre.x, centre.y, 0.5);
  live.table.add(grid);
  frameBox(box.clone().expandByPoint(new THREE.Vector3(centre.x, centre.y, 150)));
}

function showLiveObjects(objects, details) {
  clearGroup(groups.solids);
  objects.forEach((o, i) => groups.solids.add(liveSolid(o, details?.[i])));
  window.viewer.solids = groups.solids.children.length;
}

const at = (p) => (p ? `(${Math.round(p[0])}, ${Math.round(p[1])})` : '');
function changeText(c) {
  const what = `${c.class}, ${Math.round(c.height_mm)} mm`;
  if (c.kind === 'added') return `added ${what} at ${at(c.to_mm)}`;
  if (c.kind === 'removed') return `removed ${what} from ${at(c.from_mm)}`;
  if (c.kind === 'moved') return `moved ${what} from ${at(c.from_mm)} to ${at(c.to_mm)}`;
  return `${c.kind} ${what}`;
}

// One frame's line. A frame that failed keeps the last scene on show and
// says why; a frame already shown (a reconnect replays them all) is skipped.
function showFrame(f) {
  if (live.last && f.frame <= live.last.frame) return;
  const failed = f.status === 'error';
  const objects = failed ? null : f.objects || [];
  window.viewer.liveFrames.push({ frame: f.frame, status: f.status, objects: objects && objects.length });
  live.last = f;
  const text = failed ? `frame ${f.frame}: error: ${f.error}`
    : `frame ${f.frame}: ${objects.length} objects, ${Math.round(f.latency_ms)} ms`;
  $('status').textContent = text;
  $('live-text').textContent = text;
  const changes = $('changes');
  changes.innerHTML = '';
  for (const c of f.changes || []) {
    const li = document.createElement('li');
    li.textContent = changeText(c);
    changes.appendChild(li);
  }
  if (!failed) {
    growTable(objects);
    listObjects(objects, 'no objects on the table');
    showLiveObjects(objects);
    refineFromScene(f);
  }
  render();
  window.viewer.ready = true;
}

// scene.json is the newest frame's objects.json: when it is this frame's,
// the solids get their footprint's size and yaw. Best effort: a frame that
// has moved on, or a file that is not there, leaves them as they are.
async function refineFromScene(f) {
  try {
    const r = await fetch(fileUrl('scene.json'));
    if (!r.ok) return;
    const s = await r.json();
    if (live.last !== f || s.frame !== f.frame || (s.objects || []).length !== f.objects.length) return;
    showLiveObjects(f.objects, s.objects);
    render();
  } catch (e) {
    // the line's solids stay
  }
}

function followLive(info) {
  window.viewer.live = true;
  document.body.classList.add('live');
  $('run-dir').textContent = `${info.dir} (live)`;
  $('view-caption').textContent = 'table frame, mm, z up: the objects of the latest frame';
  $('status').textContent = 'live: waiting for the first frame';
  scene.add(live.table);
  resize();
  setupPlayback();
  growTable([]);
  listObjects([], 'no frame yet');
  render();
  const source = new EventSource('/api/live');
  live.source = source;
  source.addEventListener('frame', (e) => {
    try {
      showFrame(JSON.parse(e.data));
    } catch (err) {
      window.viewer.errors.push(String(err));
    }
  });
  source.addEventListener('end', (e) => {
    source.close();  // or it would connect again and replay the run
    let s = {};
    try { s = JSON.parse(e.data); } catch (err) { window.viewer.errors.push(String(err)); }
    const last = live.last ? `${$('status').textContent}; ` : '';
    const text = `${last}end of input: ${s.frames} frames (${s.failed} failed, ${s.dropped} dropped)`;
    $('status').textContent = text;
    $('live-text').textContent = text;
    window.viewer.ended = true;
    window.viewer.ready = true;
  });
  source.addEventListener('error', () => {
    if (window.viewer.ended) return;
    const lost = source.readyState === EventSource.CLOSED ? 'the live stream closed' : 'reconnecting…';
    $('status').textContent = live.last ? `frame ${live.last.frame}; ${lost}` : `live: ${lost}`;
  });
}

async function main() {
  resize();
  const info = await getJson('/api/run');
  if (info.live) {
    followLive(info);
    return;
  }
  const files = new Set(info.files);
  $('run-dir').textContent = info.dir;
  const overlay = files.has('objects_left.png') ? 'objects_left.png' : 'rectified/left_rect.png';
  const images = [];
  if (files.has(overlay)) images.push([$('overlay'), overlay]);
  if (files.has('disparity.png')) images.push([$('disparity'), 'disparity.png']);
  await Promise.all(images.map(([img, name]) => new Promise((done) => {
    img.onload = done; img.onerror = done; img.src = fileUrl(name);
  })));
  setupSliders(info);
  setupPlayback();
  await Promise.all([showCloud(files), showObjects(files), showCubes(files)]);
  frameAll();
  render();
  $('status').textContent = `${info.files.length} files`;
  window.viewer.ready = true;
}

main().catch((e) => {
  window.viewer.errors.push(String(e));
  $('status').textContent = `error: ${e.message}`;
});
