// The stereocell viewer: the run folder's pictures, the disparity
// recomputed from sliders, and the 3D table (cloud, objects, cube model,
// assembly) in three.js, all from the local server's API.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';
import { PLYLoader } from 'three/addons/PLYLoader.js';

const BACKGROUND = new THREE.Color(0xf7f7f7);
const $ = (id) => document.getElementById(id);
const fileUrl = (name) =>
  '/api/files/' + name.split('/').map(encodeURIComponent).join('/');

// What the browser test reads.
window.viewer = { ready: false, errors: [], objects: 0, disparityUpdates: 0 };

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
  const objects = (await getJson(fileUrl('objects.json'))).objects || [];
  list.innerHTML = '';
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
  if (box.isEmpty()) return;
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

async function main() {
  resize();
  const info = await getJson('/api/run');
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
