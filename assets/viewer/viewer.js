// The page of `foliated view`: renders the view model (src/viz/model.rs) with three.js. Every pose
// was computed in Rust; this file only builds meshes, places them per frame and runs the controls.
//
// URL hash (for scripts and links): `#frame=N` or `#frame=last` shows frame N (0-based) paused;
// `#frame=N&steps=K` starts at frame N and lets the animation advance K frames, then pauses. The
// status line (`<pre id="status">`) reads `ok frame=F/LAST segment=S playing|paused` once a frame
// is drawn, or `error: ...` when anything failed.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("view-data").textContent);
  var statusEl = document.getElementById("status");
  var N = D.frames.count;
  var L = D.links.length;
  var frame = 0, playing = true, steps = -1, speed = 1, acc = 0, last = null;

  function fail(e) {
    window.__errors.push(String(e && e.message ? e.message : e));
    statusEl.textContent = "error: " + window.__errors.join("; ");
    statusEl.className = "bad";
  }

  try {
    var renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    fail("WebGL is not available: " + (e && e.message ? e.message : e));
    return;
  }
  var view = document.getElementById("view");
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  var scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f4f4);
  var camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8a80, 1.6));
  var sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, -3, 5);
  scene.add(sun);

  function setPose(o, p, k) {
    k = k || 0;
    o.position.set(p[k], p[k + 1], p[k + 2]);
    o.quaternion.set(p[k + 3], p[k + 4], p[k + 5], p[k + 6]);
  }

  function geometry(s) {
    var g;
    if (s.kind === "box") {
      g = new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    } else if (s.kind === "sphere") {
      g = new THREE.SphereGeometry(s.radius, 20, 14);
    } else if (s.kind === "cylinder") {
      g = new THREE.CylinderGeometry(s.radius, s.radius, s.length, 24);
      g.rotateX(Math.PI / 2); // three's axis is y, ours z
    } else if (s.kind === "capsule") {
      g = new THREE.CapsuleGeometry(s.radius, s.length, 6, 16);
      g.rotateX(Math.PI / 2);
    } else if (s.kind === "mesh") {
      g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.Float32BufferAttribute(D.meshes[s.mesh], 3));
      g.computeVertexNormals();
    } else {
      throw new Error("unknown shape kind `" + s.kind + "`");
    }
    return g;
  }

  function body(shapes, material) {
    var group = new THREE.Group();
    shapes.forEach(function (ps) {
      var m = new THREE.Mesh(geometry(ps.shape), material);
      setPose(m, ps.pose);
      group.add(m);
    });
    return group;
  }

  var obstacleMat = new THREE.MeshLambertMaterial({ color: 0xb8b0a0, transparent: true, opacity: 0.55 });
  D.obstacles.forEach(function (o) {
    var m = new THREE.Mesh(geometry(o.shape), obstacleMat);
    setPose(m, o.pose);
    m.name = o.name;
    scene.add(m);
  });

  var linkMat = new THREE.MeshLambertMaterial({ color: 0x5a6f8c });
  var links = D.links.map(function (l) {
    var g = body(l.shapes, linkMat);
    g.name = l.name;
    scene.add(g);
    return g;
  });

  var objectMat = new THREE.MeshLambertMaterial({ color: 0xe0e0e0 });
  var object = null;
  if (D.object) {
    object = body(D.object.shapes, objectMat);
    scene.add(object);
  }

  var colour = function (f) { return new THREE.Color(D.foliations[f].colour); };
  D.placements.forEach(function (p) {
    var a = new THREE.AxesHelper(0.05);
    setPose(a, p.pose);
    scene.add(a);
    var dot = new THREE.Mesh(new THREE.SphereGeometry(0.008, 10, 8),
                             new THREE.MeshBasicMaterial({ color: colour(p.foliation) }));
    setPose(dot, p.pose);
    scene.add(dot);
  });

  var frames = D.frames;
  var segStart = [];
  frames.segment.forEach(function (s, k) { if (segStart[s] === undefined) segStart[s] = k; });
  var frameAxes = D.segments.map(function (s) {
    if (!s.constraint) return null;
    var a = new THREE.AxesHelper(0.12);
    setPose(a, s.constraint.reference);
    scene.add(a);
    return a;
  });
  // One line per segment for the gripper's path and one for the object's.
  D.segments.forEach(function (s, i) {
    var g = [], o = [];
    for (var k = 0; k < N; k++) {
      if (frames.segment[k] !== i) continue;
      g.push(frames.gripper[3 * k], frames.gripper[3 * k + 1], frames.gripper[3 * k + 2]);
      if (frames.object.length) o.push(frames.object[7 * k], frames.object[7 * k + 1], frames.object[7 * k + 2]);
    }
    var c = colour(s.foliation);
    [[g, 0.45], [o, 1.0]].forEach(function (pair) {
      if (pair[0].length < 6) return;
      var geo = new THREE.BufferGeometry();
      geo.setAttribute("position", new THREE.Float32BufferAttribute(pair[0], 3));
      scene.add(new THREE.Line(geo, new THREE.LineBasicMaterial({
        color: pair[1] < 1 ? c : c.clone().multiplyScalar(0.7), transparent: pair[1] < 1, opacity: pair[1] })));
    });
  });

  // The manifold sequence.
  document.getElementById("title").textContent = D.title;
  var list = document.getElementById("segments");
  var items = D.segments.map(function (s, i) {
    var f = D.foliations[s.foliation];
    var li = document.createElement("li");
    var sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = f.colour;
    li.appendChild(sw);
    li.appendChild(document.createTextNode(f.name + " #" + s.co_parameter + " (" + f.kind + ", " +
      s.waypoints + " waypoints" + (s.constraint ? ", constrained" : "") + ")"));
    li.addEventListener("click", function () { playing = false; show(segStart[i] || 0); });
    list.appendChild(li);
    return li;
  });

  // Camera: everything in view, from the front right, above.
  var box = new THREE.Box3().setFromObject(scene);
  var target = box.getCenter(new THREE.Vector3());
  var radius = Math.max(box.getSize(new THREE.Vector3()).length() * 0.55, 0.3);
  var sph = { r: radius * 2.3, theta: -0.95, phi: 1.05 }; // azimuth about z, polar from +z
  function placeCamera() {
    camera.position.set(
      target.x + sph.r * Math.sin(sph.phi) * Math.cos(sph.theta),
      target.y + sph.r * Math.sin(sph.phi) * Math.sin(sph.theta),
      target.z + sph.r * Math.cos(sph.phi));
    camera.lookAt(target);
  }
  var drag = null;
  renderer.domElement.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
  });
  window.addEventListener("pointerup", function () { drag = null; });
  window.addEventListener("pointermove", function (e) {
    if (!drag) return;
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      var right = new THREE.Vector3().subVectors(camera.position, target).cross(camera.up).normalize();
      var s = sph.r * 0.0015;
      target.addScaledVector(right, dx * s).addScaledVector(camera.up, dy * s);
    } else {
      sph.theta -= dx * 0.008;
      sph.phi = Math.min(Math.max(sph.phi - dy * 0.008, 0.05), Math.PI - 0.05);
    }
    draw();
  });
  renderer.domElement.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  renderer.domElement.addEventListener("wheel", function (e) {
    e.preventDefault();
    sph.r = Math.min(Math.max(sph.r * Math.exp(e.deltaY * 0.001), 0.05), 50);
    draw();
  }, { passive: false });

  var scrub = document.getElementById("scrub");
  var label = document.getElementById("label");
  var playBtn = document.getElementById("play");
  scrub.max = String(Math.max(N - 1, 0));
  scrub.addEventListener("input", function () { playing = false; show(parseInt(scrub.value, 10)); });
  playBtn.addEventListener("click", function () {
    if (!playing && frame >= N - 1) frame = 0;
    playing = !playing;
    show(frame);
  });
  document.getElementById("speed").addEventListener("change", function (e) { speed = parseFloat(e.target.value); });
  window.addEventListener("keydown", function (e) {
    if (e.key === " ") { e.preventDefault(); playBtn.click(); }
    else if (e.key === "ArrowRight") { playing = false; show(Math.min(frame + 1, N - 1)); }
    else if (e.key === "ArrowLeft") { playing = false; show(Math.max(frame - 1, 0)); }
  });

  function resize() {
    var w = Math.max(view.clientWidth, 1), h = Math.max(view.clientHeight, 1);
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = w + "px";
    renderer.domElement.style.height = h + "px";
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  window.addEventListener("resize", function () { resize(); draw(); });

  function draw() {
    placeCamera();
    renderer.render(scene, camera);
  }

  // Shows frame k: every link, the object, the current segment in the list; then draws.
  function show(k) {
    try {
      frame = Math.min(Math.max(k | 0, 0), N - 1);
      for (var l = 0; l < L; l++) setPose(links[l], frames.links, 7 * (frame * L + l));
      if (object && frames.object.length) setPose(object, frames.object, 7 * frame);
      var s = frames.segment[frame];
      if (object) objectMat.color.set(D.foliations[D.segments[s].foliation].colour).lerp(new THREE.Color(0xffffff), 0.35);
      items.forEach(function (li, i) { li.className = i === s ? "current" : ""; });
      frameAxes.forEach(function (a, i) { if (a) a.scale.setScalar(i === s ? 1.6 : 0.7); });
      scrub.value = String(frame);
      label.textContent = "frame " + frame + "/" + (N - 1) + ", segment " + (s + 1) + "/" + D.segments.length;
      playBtn.textContent = playing ? "Pause" : "Play";
      draw();
      if (!window.__errors.length) {
        statusEl.textContent = "ok frame=" + frame + "/" + (N - 1) + " segment=" + s +
          (playing ? " playing" : " paused");
        statusEl.className = "";
      }
    } catch (e) {
      fail(e);
    }
  }

  function tick(now) {
    if (playing && N > 1) {
      if (steps >= 0) {
        // Scripted: one frame per animation tick, `steps` of them.
        if (steps === 0) { playing = false; show(frame); }
        else { steps -= 1; show(frame + 1 >= N ? N - 1 : frame + 1); if (frame >= N - 1) steps = 0; }
      } else {
        acc += last === null ? 0 : Math.min(now - last, 100) * 0.03 * speed; // 30 frames/s at 1x
        var adv = Math.floor(acc);
        acc -= adv;
        if (adv > 0) {
          if (frame + adv >= N - 1) { playing = false; show(N - 1); }
          else show(frame + adv);
        }
      }
    }
    last = now;
    schedule();
  }

  // Scripted steps run on timers (deterministic under a headless browser's virtual time);
  // playback otherwise follows the display's animation frames.
  function schedule() {
    if (steps >= 0 && playing) setTimeout(function () { tick(performance.now()); }, 16);
    else requestAnimationFrame(tick);
  }

  function fromHash() {
    var h = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("=");
      if (p[0]) h[p[0]] = p[1] === undefined ? "" : decodeURIComponent(p[1]);
    });
    if (h.frame !== undefined) {
      playing = h.steps !== undefined;
      steps = h.steps !== undefined ? Math.max(parseInt(h.steps, 10) || 0, 0) : -1;
      show(h.frame === "last" ? N - 1 : parseInt(h.frame, 10) || 0);
    } else {
      show(frame);
    }
  }
  window.addEventListener("hashchange", fromHash);

  try {
    if (N < 1) throw new Error("the solution has no frames");
    resize();
    fromHash();
    schedule();
  } catch (e) {
    fail(e);
  }
})();
