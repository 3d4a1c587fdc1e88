// The player of `unicycle simulate --animate`: DATA (from the CLI) holds the sample times, each
// body's pose per sample (rotation rows and origin, ground axes, Z up) and its solid.
// `#t=SECONDS` in the address opens paused at that time. The page reports itself in
// document.body.dataset.status ("ready", or "error: ...") for tests.
(function () {
  'use strict';
  const T = THREE;
  const body = document.body;
  window.addEventListener('error', (e) => { body.dataset.status = 'error: ' + e.message; });

  const times = DATA.times;
  const tEnd = times[times.length - 1];
  const renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setSize(window.innerWidth, window.innerHeight);
  body.insertBefore(renderer.domElement, body.firstChild);

  const scene = new T.Scene();
  scene.background = new T.Color(0xf4f4f0);
  const cam = DATA.camera;
  const camera = new T.PerspectiveCamera(cam.fov, window.innerWidth / window.innerHeight, 0.01, 1000);
  camera.up.set(0, 0, 1);
  camera.position.set(cam.position[0], cam.position[1], cam.position[2]);
  const controls = new T.OrbitControls(camera, renderer.domElement);
  controls.target.set(cam.target[0], cam.target[1], cam.target[2]);
  controls.update();

  scene.add(new T.HemisphereLight(0xffffff, 0x999999, 2.2));
  const sun = new T.DirectionalLight(0xffffff, 1.2);
  sun.position.set(3, -4, 6);
  scene.add(sun);

  // The ground: a grid in the XY plane (three.js draws it in XZ).
  const g = DATA.grid;
  const grid = new T.GridHelper(g.size, g.divisions, 0x999999, 0xd0d0d0);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(g.center[0], g.center[1], 0);
  scene.add(grid);

  // The contact track, drawn up to the current time.
  let track = null;
  if (DATA.track.length > 1) {
    const pts = [];
    for (const p of DATA.track) pts.push(p[0], p[1], 0.002);
    const geom = new T.BufferGeometry();
    geom.setAttribute('position', new T.Float32BufferAttribute(pts, 3));
    track = new T.Line(geom, new T.LineBasicMaterial({ color: 0x2050b0 }));
    scene.add(track);
  }

  // A mesh whose symmetry axis (three.js cylinders: local Y) lies along body axis `axis`.
  function alongAxis(mesh, axis) {
    if (axis === 0) mesh.rotation.z = -Math.PI / 2;
    if (axis === 2) mesh.rotation.x = Math.PI / 2;
    return mesh;
  }

  function solid(b) {
    const s = b.solid;
    const group = new T.Group();
    const mat = new T.MeshStandardMaterial({ color: b.color, roughness: 0.6, metalness: 0.05 });
    if (s.kind === 'disk') {
      const disk = new T.Group();
      disk.add(new T.Mesh(new T.CylinderGeometry(s.radius, s.radius, s.thickness, 64), mat));
      // A dark mark near the rim, so that the spin shows.
      const mark = new T.Mesh(
        new T.BoxGeometry(0.25 * s.radius, s.thickness * 1.3, 0.12 * s.radius),
        new T.MeshStandardMaterial({ color: 0x202020 }));
      mark.position.set(0.75 * s.radius, 0, 0);
      disk.add(mark);
      group.add(alongAxis(disk, s.axis));
    } else if (s.kind === 'sphere') {
      group.add(new T.Mesh(new T.SphereGeometry(s.radius, 32, 16), mat));
    } else if (s.kind === 'cylinder') {
      group.add(alongAxis(new T.Mesh(new T.CylinderGeometry(s.radius, s.radius, s.length, 24), mat), s.axis));
    } else {
      group.add(new T.Mesh(new T.BoxGeometry(s.size[0], s.size[1], s.size[2]), mat));
    }
    group.matrixAutoUpdate = false;
    scene.add(group);
    return group;
  }
  const bodies = DATA.bodies.map(solid);

  // The sample at or before time t (binary search).
  function sampleAt(t) {
    let lo = 0, hi = times.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (times[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }

  const slider = document.getElementById('slider');
  const label = document.getElementById('time');
  const play = document.getElementById('play');
  const speed = document.getElementById('speed');
  slider.max = String(tEnd);

  let t = 0;
  let playing = true;
  function show(time) {
    t = Math.min(Math.max(time, 0), tEnd);
    const k = sampleAt(t);
    const p = DATA.poses[k];
    bodies.forEach((obj, i) => {
      const o = 12 * i;
      obj.matrix.set(p[o], p[o + 1], p[o + 2], p[o + 9],
        p[o + 3], p[o + 4], p[o + 5], p[o + 10],
        p[o + 6], p[o + 7], p[o + 8], p[o + 11],
        0, 0, 0, 1);
      obj.matrixWorldNeedsUpdate = true;
    });
    if (track) track.geometry.setDrawRange(0, k + 1);
    slider.value = String(t);
    label.textContent = 't = ' + t.toFixed(2) + ' s';
  }
  function setPlaying(on) {
    playing = on;
    play.textContent = on ? 'Pause' : 'Play';
  }

  play.addEventListener('click', () => {
    if (!playing && t >= tEnd) show(0);
    setPlaying(!playing);
  });
  slider.addEventListener('input', () => { setPlaying(false); show(Number(slider.value)); });
  window.addEventListener('resize', () => {
    camera.aspect = window.innerWidth / window.innerHeight;
    camera.updateProjectionMatrix();
    renderer.setSize(window.innerWidth, window.innerHeight);
  });

  const hash = /(?:^#|&)t=([0-9.eE+-]+)/.exec(window.location.hash);
  if (hash) {
    setPlaying(false);
    show(Number(hash[1]));
  } else {
    show(0);
  }

  let last = null;
  function frame(now) {
    if (last !== null && playing) {
      show(t + (now - last) / 1000 * Number(speed.value));
      if (t >= tEnd) setPlaying(false);
    }
    last = now;
    controls.update();
    renderer.render(scene, camera);
    if (body.dataset.status === undefined) {
      body.dataset.status = 'ready';
      console.log('animation ready: ' + DATA.model + ', ' + times.length + ' frames');
    }
    window.requestAnimationFrame(frame);
  }
  window.requestAnimationFrame(frame);
})();
