// The viewer of `reactionless animate`. It computes no kinematics: every link object takes the
// world pose that Pinocchio computed for the current sample (scene data "poses").
// Exposed for tests and users: window.scene (the three.js scene graph), window.animation.
const threeSource = document.getElementById("three-module").textContent;
const THREE = await import(URL.createObjectURL(new Blob([threeSource], { type: "text/javascript" })));
const D = JSON.parse(document.getElementById("scene-data").textContent);

const COLORS = { planned: 0x1f77b4, executed: 0xff7f0e, desired: 0xd62728, path: 0x2ca02c };
const css = (c) => "#" + c.toString(16).padStart(6, "0");
const N = D.planned.time.length;
const L = D.links.length;

document.getElementById("status").textContent =
  D.status === "success" ? "plan: success" : `plan: ${D.status.toUpperCase()} (${D.reason})`;
document.getElementById("status").className = D.status === "success" ? "status-success" : "status-failure";
if (D.status !== "success") document.title = `[${D.status}] ` + document.title;

// -- 3-D view ------------------------------------------------------------------------------------
const view = document.getElementById("view3d");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(view.clientWidth, view.clientHeight);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xffffff);
scene.add(new THREE.AmbientLight(0xffffff, 1.2));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(5, -8, 10);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(40, view.clientWidth / view.clientHeight, 0.05, 500);
camera.up.set(0, 0, 1); // world z up

function visualMesh(v, opacity) {
  let g;
  if (v.type === "box") g = new THREE.BoxGeometry(v.size[0], v.size[1], v.size[2]);
  else if (v.type === "sphere") g = new THREE.SphereGeometry(v.radius, 24, 16);
  else if (v.type === "cylinder") {
    g = new THREE.CylinderGeometry(v.radius, v.radius, v.length, 24);
    g.rotateX(Math.PI / 2); // URDF cylinders lie along z, three.js ones along y
  } else {
    g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(v.vertices, 3));
    g.setIndex(v.faces);
    g.computeVertexNormals();
  }
  const [r, gr, b, a] = v.color;
  const m = new THREE.MeshStandardMaterial({
    color: new THREE.Color(r, gr, b), roughness: 0.6, metalness: 0.1,
    transparent: opacity * a < 1, opacity: opacity * a,
  });
  const mesh = new THREE.Mesh(g, m);
  mesh.position.set(...v.xyz);
  mesh.quaternion.set(...v.quat);
  mesh.name = `visual:${v.link}:${v.type}`;
  return mesh;
}

function frustum(cam, color) {
  const d = cam.frustum_depth;
  const px = [[-0.5, -0.5], [cam.width - 0.5, -0.5], [cam.width - 0.5, cam.height - 0.5], [-0.5, cam.height - 0.5]];
  const far = px.map(([u, v]) => [((u - cam.cx) / cam.fx) * d, ((v - cam.cy) / cam.fy) * d, d]);
  const p = [];
  for (let k = 0; k < 4; k++) p.push(0, 0, 0, ...far[k], ...far[k], ...far[(k + 1) % 4]);
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.Float32BufferAttribute(p, 3));
  const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color }));
  lines.name = `frustum:${cam.name}`;
  return lines;
}

// one object per URDF link and motion, named "<motion>:<link>", child of the scene itself, so
// that its matrixWorld is the pose set here
const motions = { planned: D.planned };
if (D.executed) motions.executed = D.executed;
const linkObjects = {};
for (const [key, M] of Object.entries(motions)) {
  const opacity = key === "planned" ? 1.0 : 0.45;
  linkObjects[key] = D.links.map((name) => {
    const o = new THREE.Group();
    o.name = `${key}:${name}`;
    o.matrixAutoUpdate = true;
    scene.add(o);
    return o;
  });
  for (const v of D.visuals) linkObjects[key][D.links.indexOf(v.link)].add(visualMesh(v, opacity));
  for (const cam of D.cameras) {
    linkObjects[key][D.links.indexOf(cam.frame)].add(frustum(cam, key === "planned" ? 0x9467bd : COLORS.executed));
  }
  if (key === "planned") {
    const axes = new THREE.AxesHelper(0.6); // base frame: x red, y green, z blue
    axes.name = "base-axes";
    linkObjects[key][D.links.indexOf(D.base_link)].add(axes);
  }
  M.paths = M.ee_paths.map((path) => {
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(path.flat(), 3));
    const line = new THREE.Line(g, new THREE.LineBasicMaterial({ color: key === "planned" ? COLORS.path : COLORS.executed }));
    line.name = `${key}:end-effector-path`;
    scene.add(line);
    const ghost = new THREE.Line(g.clone(), new THREE.LineBasicMaterial({ color: 0xbbbbbb }));
    ghost.name = `${key}:end-effector-path-all`;
    if (key === "planned") scene.add(ghost);
    return line;
  });
}
// start pose of the base, to see the drift against
const startAxes = new THREE.AxesHelper(0.35);
startAxes.name = "base-axes-start";
const p0 = D.planned.poses[0].slice(D.links.indexOf(D.base_link) * 7);
startAxes.position.set(p0[0], p0[1], p0[2]);
startAxes.quaternion.set(p0[3], p0[4], p0[5], p0[6]);
scene.add(startAxes);
// target plates
for (const cam of D.cameras) {
  const t = cam.target;
  const pos = [];
  for (let k = 1; k + 1 < t.length; k++) pos.push(...t[0], ...t[k], ...t[k + 1]);
  const g = new THREE.BufferGeometry();
  g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
  const plate = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ color: COLORS.desired, side: THREE.DoubleSide, transparent: true, opacity: 0.5 }));
  plate.name = `target:${cam.name}`;
  scene.add(plate);
  const og = new THREE.BufferGeometry();
  og.setAttribute("position", new THREE.Float32BufferAttribute([...t.flat(), ...t[0]], 3));
  scene.add(new THREE.Line(og, new THREE.LineBasicMaterial({ color: COLORS.desired })));
}

// frame the whole scene
const box = new THREE.Box3().setFromObject(scene);
const center = box.getCenter(new THREE.Vector3());
const radius = box.getSize(new THREE.Vector3()).length() / 2;
camera.position.copy(center).add(new THREE.Vector3(-0.9, -1.6, 1.1).normalize().multiplyScalar(radius * 2.0));
camera.lookAt(center);
const controls = new THREE.OrbitControls(camera, renderer.domElement);
controls.target.copy(center);
controls.update();

// -- camera images -----------------------------------------------------------------------------
const imagesDiv = document.getElementById("images");
const canvases = D.cameras.map((cam) => {
  const fig = document.createElement("figure");
  fig.className = "cam";
  fig.style.margin = "0";
  const c = document.createElement("canvas");
  c.width = 320;
  c.height = Math.round((320 * cam.height) / cam.width);
  c.id = `image:${cam.name}`;
  const cap = document.createElement("figcaption");
  cap.textContent = `camera ${cam.name} (${cam.width} x ${cam.height} px)`;
  fig.append(cap, c);
  imagesDiv.append(fig);
  return c;
});
document.getElementById("legend").innerHTML = [
  ["planned robot / outline / trail", COLORS.planned],
  ...(D.executed ? [["executed (translucent robot)", COLORS.executed]] : []),
  ["desired outline and centroid, target plates", COLORS.desired],
  ["end-effector path", COLORS.path],
  ["camera frusta", 0x9467bd],
].map(([t, c]) => `<span><i style="background:${css(c)}"></i>${t}</span>`).join("");

function polygon(ctx, pts, s, color, dash = []) {
  ctx.beginPath();
  pts.forEach(([u, v], k) => (k ? ctx.lineTo(u * s, v * s) : ctx.moveTo(u * s, v * s)));
  ctx.closePath();
  ctx.setLineDash(dash);
  ctx.strokeStyle = color;
  ctx.stroke();
  ctx.setLineDash([]);
}

function trail(ctx, pts, upto, s, color) {
  ctx.beginPath();
  for (let i = 0; i <= upto && i < pts.length; i++) {
    const [u, v] = pts[i];
    i ? ctx.lineTo(u * s, v * s) : ctx.moveTo(u * s, v * s);
  }
  ctx.strokeStyle = color;
  ctx.stroke();
}

function drawImages(i) {
  D.cameras.forEach((cam, k) => {
    const c = canvases[k];
    const ctx = c.getContext("2d");
    const s = c.width / cam.width;
    ctx.clearRect(0, 0, c.width, c.height);
    ctx.lineWidth = 1.5;
    if (cam.desired_px) polygon(ctx, cam.desired_px, s, css(COLORS.desired), [5, 4]);
    const [du, dv] = cam.desired_centroid;
    ctx.strokeStyle = css(COLORS.desired);
    ctx.beginPath();
    ctx.moveTo(du * s - 5, dv * s - 5); ctx.lineTo(du * s + 5, dv * s + 5);
    ctx.moveTo(du * s + 5, dv * s - 5); ctx.lineTo(du * s - 5, dv * s + 5);
    ctx.stroke();
    for (const [key, M] of Object.entries(motions)) {
      const col = css(key === "planned" ? COLORS.planned : COLORS.executed);
      const img = M.images[k];
      const j = Math.min(i, img.corners_px.length - 1);
      trail(ctx, img.centroid_px, j, s, col);
      ctx.lineWidth = 2;
      polygon(ctx, img.corners_px[j], s, col);
      ctx.lineWidth = 1.5;
    }
  });
}

// -- time ----------------------------------------------------------------------------------------
const slider = document.getElementById("slider");
slider.max = String(N - 1);
const readout = document.getElementById("readout");
let frame = 0;

function setFrame(i) {
  frame = Math.max(0, Math.min(N - 1, Math.round(i)));
  for (const [key, M] of Object.entries(motions)) {
    const j = Math.min(frame, M.poses.length - 1);
    const row = M.poses[j];
    linkObjects[key].forEach((o, l) => {
      o.position.set(row[7 * l], row[7 * l + 1], row[7 * l + 2]);
      o.quaternion.set(row[7 * l + 3], row[7 * l + 4], row[7 * l + 5], row[7 * l + 6]);
    });
    M.paths.forEach((line) => line.geometry.setDrawRange(0, j + 1));
  }
  slider.value = String(frame);
  const fmt = (x) => (x === 0 ? "0" : Math.abs(x) < 1e-2 ? x.toExponential(2) : x.toFixed(3));
  let text = `t = ${D.planned.time[frame].toFixed(2)} s of ${D.planned.time[N - 1].toFixed(2)} s` +
    ` | sample ${frame + 1}/${N} | base attitude drift ${fmt(D.planned.drift_deg[frame])} deg`;
  if (D.executed) {
    const j = Math.min(frame, D.executed.drift_deg.length - 1);
    text += ` (executed ${fmt(D.executed.drift_deg[j])} deg)`;
  }
  readout.textContent = text;
  drawImages(frame);
  render();
}

function render() {
  renderer.render(scene, camera); // updates every matrixWorld
}
controls.addEventListener("change", render);
slider.addEventListener("input", () => { pause(); setFrame(Number(slider.value)); });

const playButton = document.getElementById("play");
let playing = false;
let t0 = 0;
let f0 = 0;
const dt = N > 1 ? (D.planned.time[N - 1] - D.planned.time[0]) / (N - 1) : 1;
function tick(now) {
  if (!playing) return;
  const i = f0 + (now - t0) / 1000 / dt;
  setFrame(i);
  if (frame >= N - 1) pause();
  else requestAnimationFrame(tick);
}
function play() {
  if (frame >= N - 1) setFrame(0);
  playing = true;
  playButton.textContent = "Pause";
  t0 = performance.now();
  f0 = frame;
  requestAnimationFrame(tick);
}
function pause() {
  playing = false;
  playButton.textContent = "Play";
}
playButton.addEventListener("click", () => (playing ? pause() : play()));
window.addEventListener("resize", () => {
  renderer.setSize(view.clientWidth, view.clientHeight);
  camera.aspect = view.clientWidth / view.clientHeight;
  camera.updateProjectionMatrix();
  render();
});

setFrame(0);
window.scene = scene;
window.animation = { setFrame, play, pause, Box3: THREE.Box3, Vector3: THREE.Vector3, get frame() { return frame; }, nFrames: N, ready: true };
document.body.dataset.ready = "true";
