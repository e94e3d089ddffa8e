// strabo view: draws the orbit of a strabo page (data in <script id="strabo-data">) with
// three.js. Head frame: x = subject's right, y = anterior, z = up; mm. The page exposes
// window.strabo = {frameCount, frame, setFrame(k), setTime(t_s), play(), pause()} and sets
// <body data-strabo-ready="true" data-frame-count="N"> once the scene is drawn.
(function () {
  'use strict';
  const THREE = window.THREE;
  const data = JSON.parse(document.getElementById('strabo-data').textContent);
  const N = data.t_s.length;
  const R = data.globe_radius_mm;

  // ------------------------------------------------------------------ renderer, camera
  const host = document.getElementById('scene');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  host.insertBefore(renderer.domElement, host.firstChild);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xeef1f4);
  const camera = new THREE.PerspectiveCamera(30, 1, 1, 2000);
  camera.up.set(0, 0, 1);
  // In front of the subject, to the eye's lateral side and above, so that the cornea and the
  // muscles' paths back to the orbital apex (y < 0) are both in view.
  const lateral = data.eye === 'left' ? -1 : 1;
  const target = new THREE.Vector3(0, -13, 0);
  camera.position.set(80 * lateral, 82, 48);
  const controls = new window.THREE_OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();
  scene.add(new THREE.AmbientLight(0xffffff, 0.55));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(40 * lateral, 80, 90);
  scene.add(sun);
  const fill = new THREE.DirectionalLight(0xffffff, 0.5);
  fill.position.set(-60 * lateral, -40, -30);
  scene.add(fill);

  // ------------------------------------------------------------------ orbit-fixed axes
  function label(text, color, at) {
    const c = document.createElement('canvas');
    c.width = 128; c.height = 40;
    const g = c.getContext('2d');
    g.font = '26px sans-serif'; g.fillStyle = color; g.fillText(text, 4, 28);
    const s = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(c), depthTest: false }));
    s.scale.set(9, 2.8, 1);
    s.position.copy(at);
    scene.add(s);
  }
  const axisLen = 24;
  const axes = [[new THREE.Vector3(1, 0, 0), '#c0392b', 'x right'], [new THREE.Vector3(0, 1, 0), '#27ae60', 'y anterior'],
                [new THREE.Vector3(0, 0, 1), '#2c5fb3', 'z up']];
  for (const [dir, color, text] of axes) {
    const geo = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(0, 0, 0), dir.clone().multiplyScalar(axisLen)]);
    scene.add(new THREE.Line(geo, new THREE.LineBasicMaterial({ color })));
    label(text, color, dir.clone().multiplyScalar(axisLen + 4));
  }

  // ------------------------------------------------------------------ globe, cornea, limbus
  const globe = new THREE.Group();
  scene.add(globe);
  globe.add(new THREE.Mesh(new THREE.SphereGeometry(R, 64, 40),
                           new THREE.MeshStandardMaterial({ color: 0xf4f1ea, roughness: 0.55 })));
  // SphereGeometry's polar angle is measured from +y (the globe's anterior axis): caps about
  // the anterior pole draw the iris and pupil; a torus draws the limbus.
  const rho = data.limbus_radius_mm;
  const irisAngle = Math.asin(rho / R);
  globe.add(new THREE.Mesh(new THREE.SphereGeometry(R * 1.004, 64, 12, 0, 2 * Math.PI, 0, irisAngle),
                           new THREE.MeshStandardMaterial({ color: 0x4d6a86, roughness: 0.4 })));
  globe.add(new THREE.Mesh(new THREE.SphereGeometry(R * 1.008, 48, 6, 0, 2 * Math.PI, 0, Math.asin(1.9 / R)),
                           new THREE.MeshBasicMaterial({ color: 0x111111 })));
  const limbus = new THREE.Mesh(new THREE.TorusGeometry(rho, 0.45, 10, 64),
                                new THREE.MeshBasicMaterial({ color: 0xff00ff }));
  limbus.rotation.x = -Math.PI / 2;  // torus axis z -> y
  limbus.position.set(0, Math.sqrt(R * R - rho * rho) + 0.1, 0);
  globe.add(limbus);

  // ------------------------------------------------------------------ strands and the rest
  class Polyline extends THREE.Curve {
    constructor(points) {
      super();
      this.points = points;
      this.cum = [0];
      for (let i = 1; i < points.length; ++i) this.cum.push(this.cum[i - 1] + points[i].distanceTo(points[i - 1]));
    }
    getPoint(t, out = new THREE.Vector3()) {
      const L = this.cum[this.cum.length - 1], s = t * L;
      let i = 1;
      while (i < this.cum.length - 1 && this.cum[i] < s) ++i;
      const a = this.cum[i - 1], b = this.cum[i];
      return out.copy(this.points[i - 1]).lerp(this.points[i], b > a ? (s - a) / (b - a) : 0);
    }
  }
  const parts = data.parts.map((p, i) => Object.assign({ index: i }, p));
  const strandParts = parts.filter((p) => p.kind === 'strand');
  const meshes = parts.map((p) => {
    let material;
    if (p.kind === 'strand') material = new THREE.MeshStandardMaterial({ color: 0x888888, roughness: 0.6 });
    else if (p.kind === 'elastic') material = new THREE.MeshStandardMaterial({ color: 0x6aa84f, roughness: 0.8 });
    else if (p.kind === 'pulley') material = new THREE.MeshStandardMaterial({ color: 0x1f6f78, roughness: 0.4 });
    else material = new THREE.MeshStandardMaterial({ color: 0xd08a2c, roughness: 0.4 });  // via (trochlea)
    const mesh = new THREE.Mesh(p.kind === 'pulley' || p.kind === 'via'
      ? new THREE.SphereGeometry(p.radius_mm, 20, 12) : new THREE.BufferGeometry(), material);
    scene.add(mesh);
    return mesh;
  });
  let forceMax = 1e-9;
  for (const row of data.force_gf) for (const f of row) forceMax = Math.max(forceMax, f);

  function colormap(x) {  // 0..1 -> blue, cyan, yellow, red
    x = Math.min(1, Math.max(0, x));
    const stops = [[0.17, 0.33, 0.75], [0.2, 0.75, 0.85], [0.98, 0.85, 0.25], [0.85, 0.15, 0.12]];
    const s = x * (stops.length - 1), i = Math.min(stops.length - 2, Math.floor(s)), f = s - i;
    return new THREE.Color(...stops[i].map((v, k) => v + f * (stops[i + 1][k] - v)));
  }

  // ------------------------------------------------------------------ panels
  const $ = (id) => document.getElementById(id);
  const slider = $('frame');
  slider.max = String(Math.max(0, N - 1));
  const colourBy = $('colour');
  $('title').textContent = data.model + ' (' + data.eye + ' eye)';
  $('source').textContent = data.file + (data.trajectory ? ' · ' + data.trajectory : '');
  $('frames').textContent = N + (N === 1 ? ' frame' : ' frames') +
    (N > 1 ? ', ' + data.t_s[0].toFixed(3) + '–' + data.t_s[N - 1].toFixed(3) + ' s' : '');
  const tbody = $('strand-table');
  const cells = strandParts.map((p) => {
    const tr = document.createElement('tr');
    tr.innerHTML = '<td><span class="swatch"></span>' + p.name + '</td><td></td><td></td>';
    tbody.appendChild(tr);
    return tr;
  });

  let current = -1;
  function setFrame(k) {
    k = Math.max(0, Math.min(N - 1, Math.round(k)));
    current = k;
    const q = data.q[k];
    globe.quaternion.set(q[1], q[2], q[3], q[0]);
    const byForce = colourBy.value === 'force';
    for (const p of parts) {
      const flat = data.lines[k][p.index];
      const pts = [];
      for (let i = 0; i + 2 < flat.length; i += 3) pts.push(new THREE.Vector3(flat[i], flat[i + 1], flat[i + 2]));
      const mesh = meshes[p.index];
      if (p.kind === 'pulley' || p.kind === 'via') {
        mesh.position.copy(pts[0]);
      } else if (pts.length >= 2) {
        mesh.geometry.dispose();
        mesh.geometry = new THREE.TubeGeometry(new Polyline(pts), Math.max(4, 2 * pts.length), p.radius_mm,
                                               p.kind === 'strand' ? 10 : 6, false);
      }
    }
    strandParts.forEach((p, i) => {
      const f = data.force_gf[k][p.index], a = data.innervation[k][i];
      const c = colormap(byForce ? f / forceMax : a);
      meshes[p.index].material.color.copy(c);
      cells[i].children[0].firstChild.style.background = '#' + c.getHexString();
      cells[i].children[1].textContent = a.toFixed(3);
      cells[i].children[2].textContent = f.toFixed(1);
    });
    const g = data.gaze[k];
    $('readout').textContent = 't = ' + data.t_s[k].toFixed(3) + ' s   H ' + g[0].toFixed(2) + '°  V ' +
      g[1].toFixed(2) + '°  T ' + g[2].toFixed(2) + '°';
    $('legend-label').textContent = byForce ? 'force 0 – ' + forceMax.toFixed(0) + ' gf' : 'innervation 0 – 1';
    slider.value = String(k);
    document.body.dataset.frame = String(k);
    renderer.render(scene, camera);
  }

  function resize() {
    const w = host.clientWidth, h = host.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    renderer.render(scene, camera);
  }
  window.addEventListener('resize', resize);
  controls.addEventListener('change', () => renderer.render(scene, camera));
  slider.addEventListener('input', () => { pause(); setFrame(Number(slider.value)); });
  colourBy.addEventListener('change', () => setFrame(current));

  // ------------------------------------------------------------------ playback
  let playing = false, startWall = 0, startT = 0;
  const button = $('play');
  function frameAt(t) {  // last frame at or before t
    let lo = 0, hi = N - 1;
    while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (data.t_s[mid] <= t) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function tick(now) {
    if (!playing) return;
    const speed = Number($('speed').value);
    const t = startT + speed * (now - startWall) / 1000;
    if (t >= data.t_s[N - 1]) { setFrame(N - 1); pause(); return; }
    setFrame(frameAt(t));
    requestAnimationFrame(tick);
  }
  function play() {
    if (N < 2) return;
    if (current >= N - 1) setFrame(0);
    playing = true;
    button.textContent = '❚❚ pause';
    startWall = performance.now();
    startT = data.t_s[current];
    requestAnimationFrame(tick);
  }
  function pause() { playing = false; button.textContent = '▶ play'; }
  button.addEventListener('click', () => (playing ? pause() : play()));
  if (N < 2) { button.disabled = true; slider.disabled = true; }

  // ------------------------------------------------------------------ Hess chart
  if (data.hess) drawHess(data.hess);
  function drawHess(h) {
    $('hess-section').style.display = '';
    const pts = h.points, n = Math.round(Math.sqrt(pts.length));
    const range = h.range_deg, lim = 1.6 * range, W = 300;
    const sx = (x) => (W / 2) * (1 + x / lim), sy = (y) => (W / 2) * (1 - y / lim);
    const ne = pts[0].non_fixing.eye;
    const at = pts.map((p) => {
      const a = p.non_fixing.achieved;
      return [ne === 'right' ? a.horizontal_deg : -a.horizontal_deg, a.vertical_deg];  // head-fixed right, up
    });
    let svg = '<svg viewBox="0 0 ' + W + ' ' + W + '" xmlns="http://www.w3.org/2000/svg">';
    for (let v = -30; v <= 30; v += 10) {
      svg += '<line x1="' + sx(v) + '" y1="0" x2="' + sx(v) + '" y2="' + W + '" stroke="#e4e4e4"/>';
      svg += '<line y1="' + sy(v) + '" x1="0" y2="' + sy(v) + '" x2="' + W + '" stroke="#e4e4e4"/>';
    }
    const poly = (idx, color, dash) => '<polyline fill="none" stroke="' + color + '" stroke-width="1.5"' +
      (dash ? ' stroke-dasharray="4 3"' : '') + ' points="' + idx.map((i) => sx(at[i][0]) + ',' + sy(at[i][1])).join(' ') + '"/>';
    const tgt = (idx) => '<polyline fill="none" stroke="#999" stroke-dasharray="2 3" points="' +
      idx.map((i) => sx(pts[i].gaze.right_deg) + ',' + sy(pts[i].gaze.up_deg)).join(' ') + '"/>';
    for (let r = 0; r < n; ++r) {
      const row = [], col = [];
      for (let c = 0; c < n; ++c) { row.push(r * n + c); col.push(c * n + r); }
      svg += tgt(row) + tgt(col) + poly(row, '#c0392b') + poly(col, '#c0392b');
    }
    pts.forEach((p, i) => {
      const d = p.deviation;
      svg += '<circle cx="' + sx(at[i][0]) + '" cy="' + sy(at[i][1]) + '" r="3" fill="#c0392b"><title>target (' +
        p.gaze.right_deg + ', ' + p.gaze.up_deg + ')°: H ' + d.horizontal_pd + ' Δ, V ' + d.vertical_pd + ' Δ, T ' +
        d.torsion_deg + '°</title></circle>';
      svg += '<circle cx="' + sx(p.gaze.right_deg) + '" cy="' + sy(p.gaze.up_deg) + '" r="2" fill="#777"/>';
    });
    svg += '<text x="6" y="14" font-size="11">' + ne + ' eye (' + h.fixing_eye + ' eye fixing)</text>';
    svg += '<text x="6" y="' + (W - 6) + '" font-size="10" fill="#667">right → · up ↑ · grey: targets</text></svg>';
    $('hess').innerHTML = svg;
    const lines = [];
    for (const k of ['palsy', 'stiff', 'weak', 'surgery']) if (h[k]) lines.push(k + ' ' + h[k]);
    $('hess-note').textContent = (lines.join(' · ') || 'no pathology') + ' · hering ' + h.hering;
  }

  // ------------------------------------------------------------------ start
  resize();
  function applyHash() {  // #frame=K or #t=SECONDS
    const hash = new URLSearchParams(location.hash.slice(1));
    let k0 = 0;
    if (hash.has('frame')) k0 = Number(hash.get('frame'));
    else if (hash.has('t')) k0 = frameAt(Number(hash.get('t')));
    pause();
    setFrame(Number.isFinite(k0) ? k0 : 0);
  }
  window.addEventListener('hashchange', applyHash);
  applyHash();
  window.strabo = {
    frameCount: N,
    get frame() { return current; },
    setFrame, setTime: (t) => setFrame(frameAt(t)), play, pause,
    renderer, camera, scene, controls,
  };
  document.body.dataset.frameCount = String(N);
  document.body.dataset.readyMs = performance.now().toFixed(0);  // since navigation started
  document.body.dataset.straboReady = 'true';
})();
