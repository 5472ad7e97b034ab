// The coevo replay viewer: animates one recorded trajectory (coevo.v1.Trajectory) in 3D.
// `coevo replay` and `coevo report` inline this file, three.js and the trajectory's data into one
// page that opens from disk. Frames are z-up, in centimetres. Body 2i is half A of module i and
// body 2i+1 its half B, each posed as its half's frame (the module frame at zero internal angle).
//
// The page's state is exposed as window.coevoViewer for tests and for `coevo snapshot`:
// {ready, error, step, frameCount, setStep(n), play(), pause(), playing, bodyPosition(i)}.
// A URL hash "#step=N" (or "start", "end") shows that step, paused; "&still" hides the controls.
const root = document.querySelector('.coevo-viewer');
const state = { ready: false, error: null };
window.coevoViewer = state;

function fail(message) {
  state.error = String(message);
  const box = root.querySelector('.coevo-error');
  box.textContent = 'replay failed: ' + state.error;
  box.style.display = 'block';
  console.error('coevo replay: ' + state.error);
}

try {
  await main();
} catch (e) {
  fail(e && e.stack ? e.stack : e);
}

async function main() {
  const data = JSON.parse(document.getElementById('coevo-replay-data').textContent);
  // three.js inlined in the page, or from coevo-three.js beside it (pages that share one copy).
  const inlined = document.getElementById('coevo-three');
  const source = inlined ? inlined.textContent : globalThis.COEVO_THREE_SOURCE;
  if (!source) throw new Error('three.js is missing: this page expects coevo-three.js beside it');
  const url = URL.createObjectURL(new Blob([source], { type: 'text/javascript' }));
  const THREE = await import(url);
  URL.revokeObjectURL(url);

  const frames = data.frames;  // [{s: step, t: time_s, d: distance_cm, c: [x,y,z], b: [[px,py,pz,qx,qy,qz,qw],...]}]
  const modules = data.module_count;
  if (!frames.length) throw new Error('the trajectory has no frames');

  // --- Options from the hash ---------------------------------------------------------------
  const hash = new URLSearchParams(location.hash.replace(/^#/, ''));
  const still = hash.has('still');
  if (still) root.classList.add('still');

  // --- Scene -------------------------------------------------------------------------------
  const canvasBox = root.querySelector('.coevo-canvas');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFSoftShadowMap;
  canvasBox.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 2000);
  camera.up.set(0, 0, 1);

  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.castShadow = true;
  sun.shadow.mapSize.set(2048, 2048);
  scene.add(sun, sun.target);

  // Extent of everything the robot visits, for the grid and the camera.
  const box = new THREE.Box3();
  for (const f of frames) for (const b of f.b) box.expandByPoint(new THREE.Vector3(b[0], b[1], b[2]));
  box.expandByScalar(2);
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3());
  const span = Math.max(size.x, size.y, 10);

  // Ground: a shadow catcher and a 1 cm grid, heavier every 10 cm.
  const gridSize = Math.ceil((span + 20) / 10) * 10;
  const gx = Math.round(centre.x / 10) * 10, gy = Math.round(centre.y / 10) * 10;
  const ground = new THREE.Mesh(new THREE.PlaneGeometry(gridSize, gridSize),
                                new THREE.ShadowMaterial({ opacity: 0.22 }));
  ground.position.set(gx, gy, 0);
  ground.receiveShadow = true;
  scene.add(ground);
  for (const [step, color, z] of [[1, 0xd3d6dc, 0.002], [10, 0x9aa0ab, 0.004]]) {
    const grid = new THREE.GridHelper(gridSize, gridSize / step, color, color);
    grid.rotation.x = Math.PI / 2;  // GridHelper lies in XZ; the ground is XY
    grid.position.set(gx, gy, z);
    scene.add(grid);
  }
  const axes = new THREE.AxesHelper(3);  // x red, y green, z blue at the origin
  axes.position.z = 0.006;
  scene.add(axes);

  // --- Half-module polyhedra ---------------------------------------------------------------
  const halfGeometry = data.halves.map(vertices => convexHullGeometry(THREE, vertices));
  const halfEdges = halfGeometry.map(g => new THREE.EdgesGeometry(g, 10));
  const edgeMaterial = new THREE.LineBasicMaterial({ color: 0x222222, transparent: true, opacity: 0.55 });
  const discGeometry = new THREE.CircleGeometry(0.32, 24);
  const freeMaterial = new THREE.MeshStandardMaterial({ color: 0x3b3f46, roughness: 0.5, side: THREE.DoubleSide });
  const linkedMaterial = new THREE.MeshStandardMaterial({ color: 0xffc400, roughness: 0.4, emissive: 0x553300,
                                                          side: THREE.DoubleSide });
  const linked = new Set(data.connected_faces.map(([m, f]) => m * 7 + f));
  const bodies = [];
  for (let m = 0; m < modules; ++m) {
    const hue = (m * 0.61803398875 + 0.58) % 1;
    for (let h = 0; h < 2; ++h) {
      const color = new THREE.Color().setHSL(hue, 0.62, h === 0 ? 0.40 : 0.68);
      const group = new THREE.Group();
      const mesh = new THREE.Mesh(halfGeometry[h], new THREE.MeshStandardMaterial({
        color, roughness: 0.6, metalness: 0.05, flatShading: true }));
      mesh.castShadow = true;
      mesh.receiveShadow = true;
      group.add(mesh, new THREE.LineSegments(halfEdges[h], edgeMaterial));
      // The connectors of this half's three faces: a disc at each face centre.
      for (let k = 0; k < 3; ++k) {
        const face = h * 3 + k + 1;  // 1..3 on A, 4..6 on B
        const n = data.face_normals[face - 1];
        const disc = new THREE.Mesh(discGeometry, linked.has(m * 7 + face) ? linkedMaterial : freeMaterial);
        disc.position.set(n[0] * 1.012, n[1] * 1.012, n[2] * 1.012);
        disc.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), new THREE.Vector3(n[0], n[1], n[2]));
        group.add(disc);
      }
      scene.add(group);
      bodies.push(group);
    }
  }

  // --- Centre-of-mass path: all of it faint, the part travelled so far bold ---------------
  const pathPoints = frames.map(f => new THREE.Vector3(f.c[0], f.c[1], 0.01));
  const pathGeometry = new THREE.BufferGeometry().setFromPoints(pathPoints);
  scene.add(new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: 0xb8bcc4 })));
  const travelled = new THREE.Line(pathGeometry.clone(), new THREE.LineBasicMaterial({ color: 0xe4572e }));
  scene.add(travelled);
  const startMark = new THREE.Mesh(new THREE.CircleGeometry(0.35, 24), new THREE.MeshBasicMaterial({ color: 0xe4572e }));
  startMark.position.copy(pathPoints[0]);
  scene.add(startMark);
  const comMark = new THREE.Mesh(new THREE.SphereGeometry(0.25, 16, 12),
                                 new THREE.MeshBasicMaterial({ color: 0xe4572e, depthTest: false }));
  comMark.renderOrder = 10;
  scene.add(comMark);

  // --- Camera: orbit around a target that follows the centre of mass ----------------------
  const robotBox = new THREE.Box3();
  for (const b of frames[0].b) robotBox.expandByPoint(new THREE.Vector3(b[0], b[1], b[2]));
  const robotSize = robotBox.getSize(new THREE.Vector3()).length() + 2;
  const view = { azimuth: -Math.PI / 3, elevation: 0.55, distance: Math.max(robotSize * 2.2, 16), follow: true };
  const target = new THREE.Vector3(frames[0].c[0], frames[0].c[1], 0);
  if (!still) target.set(centre.x, centre.y, 0);
  let dragging = null;
  renderer.domElement.addEventListener('pointerdown', e => { dragging = [e.clientX, e.clientY]; });
  window.addEventListener('pointerup', () => { dragging = null; });
  window.addEventListener('pointermove', e => {
    if (!dragging) return;
    view.azimuth -= (e.clientX - dragging[0]) * 0.008;
    view.elevation = Math.min(1.5, Math.max(0.05, view.elevation + (e.clientY - dragging[1]) * 0.008));
    dragging = [e.clientX, e.clientY];
    render();
  });
  renderer.domElement.addEventListener('wheel', e => {
    e.preventDefault();
    view.distance = Math.min(500, Math.max(4, view.distance * Math.exp(e.deltaY * 0.001)));
    render();
  }, { passive: false });

  // --- Controls ----------------------------------------------------------------------------
  const slider = root.querySelector('.coevo-slider');
  const playButton = root.querySelector('.coevo-play');
  const speedSelect = root.querySelector('.coevo-speed');
  const followBox = root.querySelector('.coevo-follow');
  const hud = root.querySelector('.coevo-hud');
  const last = frames.length - 1;
  slider.max = String(last);
  const period = data.control_period_s > 0 ? data.control_period_s : 0.1;
  let position = 0;  // fractional frame index
  let playing = false;
  let lastTime = null;

  function pose(p) {
    const i = Math.min(Math.floor(p), last), j = Math.min(i + 1, last), a = p - i;
    const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
    for (let k = 0; k < bodies.length; ++k) {
      const u = frames[i].b[k], v = frames[j].b[k];
      bodies[k].position.set(u[0] + (v[0] - u[0]) * a, u[1] + (v[1] - u[1]) * a, u[2] + (v[2] - u[2]) * a);
      qa.set(u[3], u[4], u[5], u[6]);
      qb.set(v[3], v[4], v[5], v[6]);
      bodies[k].quaternion.copy(qa.slerp(qb, a));
    }
    const ci = frames[i].c, cj = frames[j].c;
    comMark.position.set(ci[0] + (cj[0] - ci[0]) * a, ci[1] + (cj[1] - ci[1]) * a, ci[2] + (cj[2] - ci[2]) * a);
    travelled.geometry.setDrawRange(0, i + 1);
    if (view.follow) target.set(comMark.position.x, comMark.position.y, 0);
    const f = frames[Math.round(p)];
    hud.innerHTML = `<b>step ${f.s}</b> / ${frames[last].s} &middot; t = ${f.t.toFixed(2)} s &middot; ` +
      `distance so far <b>${f.d.toFixed(2)} cm</b> (final ${frames[last].d.toFixed(2)} cm) &middot; ` +
      `${modules} modules &middot; grid 1 cm, bold every 10 cm`;
    state.step = f.s;
    state.position = p;
  }

  function render() {
    const w = canvasBox.clientWidth || 800, h = canvasBox.clientHeight || 500;
    const canvas = renderer.domElement;
    if (canvas.width !== Math.floor(w * renderer.getPixelRatio()) || canvas.height !== Math.floor(h * renderer.getPixelRatio())) {
      renderer.setSize(w, h, false);
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
    }
    const ce = Math.cos(view.elevation);
    camera.position.set(target.x + view.distance * ce * Math.cos(view.azimuth),
                        target.y + view.distance * ce * Math.sin(view.azimuth),
                        target.z + view.distance * Math.sin(view.elevation));
    camera.lookAt(target.x, target.y, target.z + 1);
    sun.position.set(target.x + 20, target.y - 15, 40);
    sun.target.position.set(target.x, target.y, 0);
    const s = Math.max(span, 20);
    Object.assign(sun.shadow.camera, { left: -s, right: s, top: s, bottom: -s, near: 1, far: 120 });
    sun.shadow.camera.updateProjectionMatrix();
    renderer.render(scene, camera);
    state.renders = (state.renders || 0) + 1;
  }

  function setPosition(p) {
    position = Math.min(Math.max(p, 0), last);
    slider.value = String(Math.round(position));
    pose(position);
    render();
  }

  function setPlaying(on) {
    playing = on && last > 0;
    if (playing && position >= last) position = 0;
    playButton.textContent = playing ? 'Pause' : 'Play';
    state.playing = playing;
    lastTime = null;
    if (playing) requestAnimationFrame(tick);
  }

  function tick(now) {
    if (!playing) return;
    if (lastTime !== null) {
      const speed = Number(speedSelect.value) || 1;
      const p = position + ((now - lastTime) / 1000) * speed / period;
      if (p >= last) {
        setPosition(last);
        setPlaying(false);
        return;
      }
      setPosition(p);
    }
    lastTime = now;
    requestAnimationFrame(tick);
  }

  slider.addEventListener('input', () => { setPlaying(false); setPosition(Number(slider.value)); });
  playButton.addEventListener('click', () => setPlaying(!playing));
  followBox.addEventListener('change', () => { view.follow = followBox.checked; setPosition(position); });
  window.addEventListener('resize', render);
  window.addEventListener('keydown', e => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'range') return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    if (e.key === 'ArrowRight') { setPlaying(false); setPosition(Math.round(position) + 1); }
    if (e.key === 'ArrowLeft') { setPlaying(false); setPosition(Math.round(position) - 1); }
  });

  Object.assign(state, {
    frameCount: frames.length,
    setStep(n) { setPlaying(false); setPosition(frames.findIndex(f => f.s >= n) === -1 ? last : frames.findIndex(f => f.s >= n)); },
    play() { setPlaying(true); },
    pause() { setPlaying(false); },
    bodyPosition(i) { return bodies[i].position.toArray(); },
  });

  // A requested step shows still; otherwise the replay starts playing.
  const asked = hash.get('step');
  if (asked !== null) {
    let index = asked === 'start' ? 0 : asked === 'end' ? last : frames.findIndex(f => f.s === Number(asked));
    if (index < 0) throw new Error(`#step=${asked}: the trajectory has steps ${frames[0].s}..${frames[last].s}`);
    view.follow = true;
    setPosition(index);
  } else {
    setPosition(0);
    setPlaying(!root.hasAttribute('data-paused'));
  }
  state.ready = true;
  document.documentElement.setAttribute('data-coevo-ready', '1');
}

// The convex hull of a few points as a flat-shaded BufferGeometry: every plane through three
// points with all the others behind it is a face; its points are sorted around the face centre.
function convexHullGeometry(THREE, vertices) {
  const p = vertices.map(v => new THREE.Vector3(v[0], v[1], v[2]));
  const eps = 1e-6;
  const planes = [];
  for (let i = 0; i < p.length; ++i) for (let j = i + 1; j < p.length; ++j) for (let k = j + 1; k < p.length; ++k) {
    const n = new THREE.Vector3().subVectors(p[j], p[i]).cross(new THREE.Vector3().subVectors(p[k], p[i]));
    if (n.length() < eps) continue;
    n.normalize();
    let d = n.dot(p[i]);
    let above = 0, below = 0;
    for (const q of p) {
      const s = n.dot(q) - d;
      if (s > eps) ++above; else if (s < -eps) ++below;
    }
    if (above && below) continue;
    if (above) { n.negate(); d = -d; }
    if (!planes.some(pl => pl.n.distanceTo(n) < 1e-5 && Math.abs(pl.d - d) < 1e-5)) planes.push({ n, d });
  }
  const positions = [], normals = [];
  for (const { n, d } of planes) {
    const face = p.filter(q => Math.abs(n.dot(q) - d) < 1e-5);
    const c = face.reduce((a, q) => a.add(q), new THREE.Vector3()).divideScalar(face.length);
    const u = new THREE.Vector3().subVectors(face[0], c).normalize();
    const w = new THREE.Vector3().crossVectors(n, u);
    face.sort((a, b) => {
      const da = new THREE.Vector3().subVectors(a, c), db = new THREE.Vector3().subVectors(b, c);
      return Math.atan2(da.dot(w), da.dot(u)) - Math.atan2(db.dot(w), db.dot(u));
    });
    for (let t = 1; t + 1 < face.length; ++t) {
      for (const q of [face[0], face[t], face[t + 1]]) {
        positions.push(q.x, q.y, q.z);
        normals.push(n.x, n.y, n.z);
      }
    }
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(positions, 3));
  g.setAttribute('normal', new THREE.Float32BufferAttribute(normals, 3));
  return g;
}
