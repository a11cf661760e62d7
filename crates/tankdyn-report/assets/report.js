// tankdyn report: draws the plots and the 3D player of report.html from the data the page
// carries (a JSON description in #td-data, float arrays as base64 in #td-bin-N). The charting
// is uPlot's and the 3D drawing three.js's (window.uPlot, window.TDVendor: the bundle built
// by web/build.mjs and embedded by crates/tankdyn-report); this file only configures them.
// Without the bundle the page keeps its static tables and says how to get the plots.
// window.tdReport is the page's state for the browser test (web/test/browser.mjs).
(function () {
  "use strict";
  const report = (window.tdReport = { plots: [], player: null, errors: [], ready: false });
  const TD = JSON.parse(document.getElementById("td-data").textContent);

  // ---- data: float arrays by reference {blob, offset, length, type}
  const blobs = [];
  function blob(i) {
    if (!blobs[i]) {
      const text = document.getElementById("td-bin-" + i).textContent.trim();
      // The browser's own decoder where it has one (Chromium 140, Firefox 133, Safari 18.2):
      // a 60 s multibody report's 10 MB of poses decode in tens of ms instead of the
      // 150–500 ms of atob and a byte loop (docs/benchmarks.md, "The HTML report").
      let bytes;
      if (typeof Uint8Array.fromBase64 === "function") {
        bytes = Uint8Array.fromBase64(text);
      } else {
        const bin = atob(text);
        bytes = new Uint8Array(bin.length);
        for (let k = 0; k < bin.length; k++) bytes[k] = bin.charCodeAt(k);
      }
      blobs[i] = bytes.buffer;
    }
    return blobs[i];
  }
  function arr(ref) {
    if (ref == null) return null;
    const b = blob(ref.blob);
    return ref.type === "f64"
      ? new Float64Array(b, ref.offset, ref.length)
      : new Float32Array(b, ref.offset, ref.length);
  }

  if (typeof window.uPlot === "undefined") {
    report.ready = true;
    document.body.setAttribute("data-td-ready", "1");
    return; // the static page: its note (#td-no-bundle) stays visible
  }
  const note = document.getElementById("td-no-bundle");
  if (note) note.remove();

  const palette = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"];
  const fmt = (v) => (v == null || !isFinite(v) ? "–" : Math.abs(v) >= 1e4 || (Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(4) : v.toPrecision(5));

  // Tick labels with as many decimals as the tick spacing needs (a narrow range such as
  // 1.5096…1.5101 Hz keeps its digits); exponent form for very large or small values.
  function ticks(splits, incr, log) {
    const big = splits.some((v) => v != null && v !== 0 && (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-4));
    if (big || log || !(incr > 0))
      return splits.map((v) => (v == null ? "" : v === 0 ? "0" : big ? v.toExponential(2) : String(+v.toPrecision(4))));
    const e = Math.floor(Math.log10(incr));
    const lead = incr / Math.pow(10, e);
    const d = Math.max(0, Math.min(12, -e + (Math.abs(lead - Math.round(lead)) > 1e-6 ? 1 : 0)));
    return splits.map((v) => (v == null ? "" : v.toFixed(d)));
  }

  // ---- the player's time, drawn as a line on every plot over time
  let playerTime = null;
  const timePlots = [];
  function markTime(t) {
    playerTime = t;
    for (const u of timePlots) u.redraw(false, false);
  }

  function marksPlugin(marks) {
    return {
      hooks: {
        draw: [
          (u) => {
            const ctx = u.ctx;
            const { top, height, left, width } = u.bbox;
            ctx.save();
            ctx.font = `${Math.round(11 * devicePixelRatio)}px sans-serif`;
            for (const m of marks || []) {
              const x = Math.round(u.valToPos(m.x, "x", true));
              if (x < left || x > left + width) continue;
              ctx.strokeStyle = m.color || "#555";
              ctx.setLineDash([5 * devicePixelRatio, 4 * devicePixelRatio]);
              ctx.lineWidth = devicePixelRatio;
              ctx.beginPath();
              ctx.moveTo(x, top);
              ctx.lineTo(x, top + height);
              ctx.stroke();
              ctx.fillStyle = m.color || "#333";
              ctx.fillText(m.label, x + 3 * devicePixelRatio, top + 12 * devicePixelRatio);
            }
            if (u._tdTime && playerTime != null) {
              const x = Math.round(u.valToPos(playerTime, "x", true));
              if (x >= left && x <= left + width) {
                ctx.setLineDash([]);
                ctx.strokeStyle = "#e00";
                ctx.lineWidth = 1.5 * devicePixelRatio;
                ctx.beginPath();
                ctx.moveTo(x, top);
                ctx.lineTo(x, top + height);
                ctx.stroke();
              }
            }
            ctx.restore();
          },
        ],
      },
    };
  }

  // Several series with their own x arrays on one x axis (uPlot.join); a plot whose series
  // share one x array keeps it as it is.
  function aligned(spec) {
    const xs = spec.series.map((s) => arr(s.x));
    const ys = spec.series.map((s) => arr(s.y));
    const same = spec.series.every((s) => JSON.stringify(s.x) === JSON.stringify(spec.series[0].x));
    if (same) return [xs[0], ...ys];
    return uPlot.join(xs.map((x, i) => [x, ys[i]]));
  }

  function makePlot(spec, host) {
    const el = document.createElement("div");
    el.className = "td-plot";
    el.id = spec.id;
    host.appendChild(el);
    const data = aligned(spec);
    const width = spec.width || Math.max(320, Math.min(host.clientWidth || 900, 1100));
    const scatter = spec.kind === "scatter";
    const opts = {
      title: spec.title,
      width,
      height: spec.height || 260,
      plugins: [marksPlugin(spec.marks)],
      cursor: spec.x_is_time ? { sync: { key: "time", setSeries: true } } : {},
      scales: {
        x: { time: false, distr: spec.xlog ? 3 : 1 },
        y: { distr: spec.ylog ? 3 : 1 },
      },
      axes: [
        { label: spec.xlabel, values: (u, sp, i, space, incr) => ticks(sp, incr, spec.xlog) },
        { label: spec.ylabel, size: 76, values: (u, sp, i, space, incr) => ticks(sp, incr, spec.ylog) },
      ],
      series: [
        { label: spec.xlabel, value: (u, v) => fmt(v) },
        ...spec.series.map((s, i) => ({
          label: s.label,
          stroke: palette[i % palette.length],
          width: 1.25,
          spanGaps: true,
          value: (u, v) => fmt(v),
          ...(scatter ? { paths: () => null, points: { show: true, size: 7, fill: palette[i % palette.length] } } : { points: { show: false } }),
        })),
      ],
    };
    const u = new uPlot(opts, data, el);
    // the first view (a spectrum's band of interest); a double click shows all the data
    if (spec.xrange) u.setScale("x", { min: spec.xrange[0], max: spec.xrange[1] });
    u._tdTime = !!spec.x_is_time;
    if (spec.x_is_time) {
      timePlots.push(u);
      // a click (not a drag) on a plot over time moves the player there
      u.over.addEventListener("click", () => {
        if (report.player && u.select.width < 2 && u.cursor.left >= 0) report.player.setTime(u.posToVal(u.cursor.left, "x"));
      });
    }
    if (spec.note) {
      const p = document.createElement("p");
      p.className = "td-note";
      p.textContent = spec.note;
      host.appendChild(p);
    }
    let points = 0;
    for (let i = 1; i < data.length; i++) for (const v of data[i]) if (v != null && isFinite(v)) points++;
    report.plots.push({ id: spec.id, title: spec.title, series: spec.series.length, points });
    return u;
  }

  function plotGroup(group) {
    const host = document.getElementById(group.host);
    if (!host) throw new Error("no element #" + group.host + " for the plots");
    for (const spec of group.plots) makePlot(spec, host);
  }

  // The channel explorer: any channel of any run, over time.
  function explorer(ex) {
    const host = document.getElementById(ex.host);
    if (!host) return;
    const sel = document.createElement("select");
    sel.id = "td-explorer-select";
    for (const name of ex.channels) {
      const o = document.createElement("option");
      o.value = name;
      o.textContent = name;
      sel.appendChild(o);
    }
    const label = document.createElement("label");
    label.textContent = "channel ";
    label.appendChild(sel);
    host.appendChild(label);
    const slot = document.createElement("div");
    host.appendChild(slot);
    let current = null;
    const show = () => {
      if (current) {
        const i = timePlots.indexOf(current);
        if (i >= 0) timePlots.splice(i, 1);
        report.plots = report.plots.filter((p) => p.id !== "td-explorer");
        current.destroy();
        slot.innerHTML = "";
      }
      const c = ex.series[sel.value];
      current = makePlot(
        { id: "td-explorer", title: sel.value, xlabel: "time [s]", ylabel: c.unit ? `${sel.value} [${c.unit}]` : sel.value, x_is_time: true, series: c.runs, note: ex.note },
        slot
      );
    };
    sel.addEventListener("change", show);
    if (ex.initial) sel.value = ex.initial;
    show();
  }

  // ---- the 3D player
  function player(P) {
    const host = document.getElementById(P.host);
    const { THREE, OrbitControls } = window.TDVendor;
    const times = arr(P.time);
    const poses = arr(P.poses);
    const nb = P.bodies.length;
    const stride = nb * 7;
    const canvasBox = document.createElement("div");
    canvasBox.className = "td-canvas";
    host.appendChild(canvasBox);
    const W = Math.max(320, Math.min(host.clientWidth || 960, 1100));
    const H = Math.round(W * 0.5);
    const renderer = new THREE.WebGLRenderer({ antialias: true });
    renderer.setPixelRatio(Math.min(devicePixelRatio, 2));
    renderer.setSize(W, H);
    canvasBox.appendChild(renderer.domElement);
    renderer.domElement.id = "td-player-canvas";
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(0xeef2f6);
    scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(-20, 30, 40);
    scene.add(sun);
    const camera = new THREE.PerspectiveCamera(35, W / H, 0.1, 2000);
    camera.up.set(0, 0, 1);
    const controls = new OrbitControls(camera, renderer.domElement);
    const colours = { hull: 0x6b7a4f, turret: 0x7d8c5c, gun: 0x4a5236, arm: 0x555555, road_wheel: 0x2f2f2f, sprocket: 0x8a6d3b, crank: 0x666666, idler: 0x3c3c3c, roller: 0x444444, shoe: 0x9a9a9a, other: 0xaa4444 };
    const materials = {};
    // hull and turret see-through at first, so that the running gear under them shows
    const seeThrough = ["hull", "turret"];
    const bodies = P.bodies.map((b) => {
      const mat = (materials[b.kind] ||= new THREE.MeshLambertMaterial({
        color: colours[b.kind] ?? 0x999999,
        transparent: seeThrough.includes(b.kind),
        opacity: seeThrough.includes(b.kind) ? 0.45 : 1,
        depthWrite: !seeThrough.includes(b.kind),
      }));
      const geo = b.shape === "box" ? new THREE.BoxGeometry(b.size[0], b.size[1], b.size[2]) : new THREE.CylinderGeometry(b.radius, b.radius, b.length, 28);
      const mesh = new THREE.Mesh(geo, mat);
      mesh.position.set(b.offset[0], b.offset[1], b.offset[2]);
      mesh.quaternion.set(b.rotation[0], b.rotation[1], b.rotation[2], b.rotation[3]);
      const node = new THREE.Object3D();
      node.name = b.name;
      node.add(mesh);
      scene.add(node);
      return node;
    });
    const hullIndex = Math.max(0, P.bodies.findIndex((b) => b.kind === "hull"));
    // the ground: a grid under the lowest point of the first frame
    let zmin = Infinity, xmin = Infinity, xmax = -Infinity;
    for (let k = 0; k < times.length; k += Math.max(1, Math.floor(times.length / 50)))
      for (let b = 0; b < nb; b++) {
        const o = k * stride + b * 7;
        zmin = Math.min(zmin, poses[o + 2]);
        xmin = Math.min(xmin, poses[o]);
        xmax = Math.max(xmax, poses[o]);
      }
    const span = Math.ceil((xmax - xmin + 20) / 10) * 10;
    const grid = new THREE.GridHelper(span, span, 0x99a3ad, 0xc9d0d6);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(0.5 * (xmin + xmax), 0, zmin - 0.15);
    scene.add(grid);

    const qa = new THREE.Quaternion(), qb = new THREE.Quaternion();
    const state = { time: times[0], frame: 0, playing: false, speed: 1, preset: "three-quarter", follow: true };
    function apply(t) {
      t = Math.min(Math.max(t, times[0]), times[times.length - 1]);
      // the frame at or before t, and the share of the way to the next one
      let lo = 0, hi = times.length - 1;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (times[mid] <= t) lo = mid; else hi = mid;
      }
      if (times[hi] <= t) lo = hi;
      const k1 = Math.min(lo + 1, times.length - 1);
      const a = k1 > lo ? (t - times[lo]) / (times[k1] - times[lo]) : 0;
      for (let b = 0; b < nb; b++) {
        const o0 = lo * stride + b * 7, o1 = k1 * stride + b * 7;
        const n = bodies[b];
        n.position.set(
          poses[o0] + a * (poses[o1] - poses[o0]),
          poses[o0 + 1] + a * (poses[o1 + 1] - poses[o0 + 1]),
          poses[o0 + 2] + a * (poses[o1 + 2] - poses[o0 + 2])
        );
        qa.set(poses[o0 + 3], poses[o0 + 4], poses[o0 + 5], poses[o0 + 6]);
        qb.set(poses[o1 + 3], poses[o1 + 4], poses[o1 + 5], poses[o1 + 6]);
        n.quaternion.slerpQuaternions(qa, qb, a);
      }
      state.time = t;
      state.frame = lo;
    }
    const presets = {
      "three-quarter": [-7, 11, 5],
      side: [0, 14, 1.2],
      front: [14, 0, 2.0],
      rear: [-14, 0, 2.0],
      top: [0, 0.01, 20],
    };
    let lastHull = null;
    function setPreset(name) {
      state.preset = name;
      const h = bodies[hullIndex].position;
      const d = presets[name];
      camera.position.set(h.x + d[0], h.y + d[1], h.z + d[2]);
      controls.target.copy(h);
      controls.update();
      lastHull = h.clone();
    }
    function follow() {
      if (!state.follow || !lastHull) return;
      const h = bodies[hullIndex].position;
      const dx = h.x - lastHull.x, dy = h.y - lastHull.y, dz = h.z - lastHull.z;
      camera.position.x += dx; camera.position.y += dy; camera.position.z += dz;
      controls.target.x += dx; controls.target.y += dy; controls.target.z += dz;
      controls.update();
      lastHull.copy(h);
    }
    function render() {
      renderer.render(scene, camera);
    }

    // ---- controls
    const bar = document.createElement("div");
    bar.className = "td-controls";
    const play = document.createElement("button");
    play.id = "td-play";
    play.textContent = "▶ play";
    const slider = document.createElement("input");
    slider.type = "range";
    slider.id = "td-timeline";
    slider.min = times[0];
    slider.max = times[times.length - 1];
    slider.step = "any";
    slider.value = times[0];
    const clock = document.createElement("span");
    clock.className = "td-clock";
    const speed = document.createElement("select");
    speed.id = "td-speed";
    for (const s of [0.1, 0.25, 0.5, 1, 2, 4]) {
      const o = document.createElement("option");
      o.value = s;
      o.textContent = `${s}×`;
      if (s === 1) o.selected = true;
      speed.appendChild(o);
    }
    const cams = document.createElement("select");
    cams.id = "td-camera";
    for (const n of Object.keys(presets)) {
      const o = document.createElement("option");
      o.value = n;
      o.textContent = `camera: ${n}`;
      cams.appendChild(o);
    }
    const fol = document.createElement("label");
    const folBox = document.createElement("input");
    folBox.type = "checkbox";
    folBox.checked = true;
    fol.append(folBox, " follow the hull");
    const see = document.createElement("label");
    const seeBox = document.createElement("input");
    seeBox.type = "checkbox";
    seeBox.checked = true;
    seeBox.id = "td-see-through";
    see.append(seeBox, " see-through hull");
    seeBox.addEventListener("change", () => {
      for (const k of seeThrough) {
        const m = materials[k];
        if (!m) continue;
        m.transparent = seeBox.checked;
        m.opacity = seeBox.checked ? 0.45 : 1;
        m.depthWrite = !seeBox.checked;
        m.needsUpdate = true;
      }
      render();
    });
    bar.append(play, slider, clock, speed, cams, fol, see);
    host.appendChild(bar);

    function setTime(t) {
      apply(t);
      follow();
      slider.value = state.time;
      clock.textContent = `t = ${state.time.toFixed(3)} s`;
      markTime(state.time);
      render();
    }
    slider.addEventListener("input", () => setTime(parseFloat(slider.value)));
    speed.addEventListener("change", () => (state.speed = parseFloat(speed.value)));
    cams.addEventListener("change", () => { setPreset(cams.value); render(); });
    folBox.addEventListener("change", () => (state.follow = folBox.checked));
    controls.addEventListener("change", render);
    let last = null;
    function tick(now) {
      if (!state.playing) return;
      if (last != null) {
        let t = state.time + ((now - last) / 1000) * state.speed;
        if (t > times[times.length - 1]) t = times[0];
        setTime(t);
      }
      last = now;
      requestAnimationFrame(tick);
    }
    function setPlaying(on) {
      state.playing = on;
      play.textContent = on ? "❚❚ pause" : "▶ play";
      last = null;
      if (on) requestAnimationFrame(tick);
    }
    play.addEventListener("click", () => setPlaying(!state.playing));

    apply(times[0]);
    setPreset(state.preset);
    setTime(times[0]);

    return {
      setTime,
      play: () => setPlaying(true),
      pause: () => setPlaying(false),
      setSpeed: (s) => { state.speed = s; speed.value = s; },
      setCamera: (n) => { setPreset(n); render(); },
      frames: times.length,
      bodies: nb,
      // the scene as drawn: the time and every body's pose, by name
      state: () => {
        const hull = bodies[hullIndex];
        return {
          time: state.time,
          frame: state.frame,
          playing: state.playing,
          hull: { name: hull.name, position: hull.position.toArray(), quaternion: hull.quaternion.toArray() },
        };
      },
      // renders a frame and counts the pixels that differ from the background, and the
      // distinct colours among them (a blank frame has none)
      pixelStats: () => {
        render();
        const gl = renderer.getContext();
        const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
        const px = new Uint8Array(w * h * 4);
        gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
        const bg = [0xee, 0xf2, 0xf6];
        let differ = 0;
        const colours = new Set();
        for (let i = 0; i < px.length; i += 4) {
          if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 12) {
            differ++;
            if (colours.size < 4096) colours.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
          }
        }
        return { width: w, height: h, differ, colours: colours.size };
      },
    };
  }

  try {
    for (const g of TD.plot_groups || []) plotGroup(g);
    if (TD.explorer) explorer(TD.explorer);
    if (TD.player) report.player = player(TD.player);
  } catch (e) {
    report.errors.push(String(e && e.stack ? e.stack : e));
    console.error(e);
  }
  report.ready = true;
  document.body.setAttribute("data-td-ready", "1");
})();
