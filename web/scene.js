// The scene of walkers: N individuals from POST /v1/variations side by
// side on one floor, each on its own lane, walking its own path with its own
// cycle length and phase; one of them can be connected to a wave
// (POST /v1/connect). The geometry at the top is pure (clips and time in,
// positions out); the page wiring below it takes the page's API helpers.
import { parseBvh, forwardKinematics, clipFraming, bodyCentre, toePoint } from './bvh.js';

// ---------------------------------------------------------------- geometry

/**
 * What the scene needs of one clip: its framing, the body centre of every
 * frame, the lowest foot point over the clip (file units; the ankles and
 * toes of `ankles`, or every body point when none is named), and the travel
 * of one pass through the clip along its walking direction (file units; a
 * seamless loop adds the step from its last frame back to its first).
 */
export function prepareWalker(clip, { ankles = [], seamless = true } = {}) {
  const framing = clipFraming(clip);
  const feet = [];
  for (const name of ankles) {
    const ankle = clip.joints.findIndex((j) => j.name === name);
    if (ankle < 0) continue;
    feet.push((pose) => pose.joints[ankle], toePoint(clip, ankle));
  }
  const centres = [];
  let lowest = Infinity;
  for (let f = 0; f < clip.frames; f++) {
    const pose = forwardKinematics(clip, f);
    centres.push(bodyCentre(pose, framing.body));
    const points = feet.length
      ? feet.map((at) => at(pose))
      : pose.joints.filter((_, i) => framing.body[i]).concat(pose.ends);
    for (const p of points) if (p && p[1] < lowest) lowest = p[1];
  }
  // Turn the walking direction onto the scene's +U axis (a rotation about +Y).
  const turn = Math.PI / 2 - framing.heading;
  const cos = Math.cos(turn);
  const sin = Math.sin(turn);
  const origin = centres.length ? [centres[0][0], centres[0][2]] : [0, 0];
  const toPath = (p) => {
    const dx = p[0] - origin[0];
    const dz = p[2] - origin[1];
    return [dx * cos + dz * sin, -dx * sin + dz * cos];
  };
  const n = clip.frames;
  const last = n ? toPath(centres[n - 1])[0] : 0;
  const loopTravel = seamless && n > 1 ? (last * n) / (n - 1) : last;
  return { clip, framing, centres, lowest: Number.isFinite(lowest) ? lowest : 0, loopTravel, toPath };
}

/** The frame shown `elapsed` seconds into a looping clip, and how many passes came before. */
export function loopFrame(clip, elapsed) {
  const n = Math.max(1, clip.frames);
  const k = Math.max(0, Math.floor(elapsed / clip.frameTime + 1e-9));
  return { frame: k % n, loops: Math.floor(k / n) };
}

/** `u` wrapped into [-length/2, length/2): a walker leaving the path at one end comes back at the other. */
export function wrapPath(u, length) {
  return u - length * Math.floor((u + length / 2) / length);
}

/**
 * An orthographic camera looking at the scene (U along the paths, Y up, W
 * across the lanes) from `yaw` and `pitch` degrees, fitted to a canvas of
 * `width` x `height` pixels around the floor box and a body `tall` high.
 * `project` gives canvas pixels, `depth` grows toward the viewer.
 */
export function sceneCamera({ uMin, uMax, wMin, wMax, tall }, width, height, yaw = -14, pitch = 34) {
  const cy = Math.cos((yaw * Math.PI) / 180);
  const sy = Math.sin((yaw * Math.PI) / 180);
  const cp = Math.cos((pitch * Math.PI) / 180);
  const sp = Math.sin((pitch * Math.PI) / 180);
  const view = ([u, y, w]) => {
    const x = u * cy + w * sy;
    const z = -u * sy + w * cy;
    return [x, y * cp - z * sp, z * cp + y * sp];
  };
  let x0 = Infinity;
  let x1 = -Infinity;
  let y0 = Infinity;
  let y1 = -Infinity;
  for (const u of [uMin, uMax]) {
    for (const w of [wMin, wMax]) {
      for (const y of [0, tall]) {
        const [x, v] = view([u, y, w]);
        x0 = Math.min(x0, x);
        x1 = Math.max(x1, x);
        y0 = Math.min(y0, v);
        y1 = Math.max(y1, v);
      }
    }
  }
  const scale = Math.min((0.94 * width) / (x1 - x0 || 1), (0.9 * height) / (y1 - y0 || 1));
  const mx = (x0 + x1) / 2;
  const my = (y0 + y1) / 2;
  return {
    scale,
    project: (p) => {
      const [x, v] = view(p);
      return [width / 2 + scale * (x - mx), height / 2 - scale * (v - my)];
    },
    depth: (p) => view(p)[2],
  };
}

// ---------------------------------------------------------------- the page

const DEMO = 'demo';
const CYCLES = 4;

/**
 * Wires the scene into the page. `page` holds the page's helpers:
 * {api, run, showReport, endpointAvailable, ApiProblem, clipFrom, state, colours, sideOf}.
 */
export function initScene(page) {
  const $ = (id) => document.getElementById(id);
  const scene = {
    active: false,
    walkers: [], // {id, index, text, report, prepared, t0, uOffset, lane}
    floor: null,
    pathLength: 1,
    laneSpacing: 1,
    tall: 1,
    time: 0,
    last: null,
    seq: 0,
    answers: 0,
    waveWalker: null,
    waves: 0,
    lastRequest: null,
    demo: null, // {id, features}
    models: new Map(), // model id -> features
    waveClips: new Map(), // skeleton -> {text, names}
    chosen: 0,
  };
  window.motionsmithPreview.scene = scene;

  function setMode(mode) {
    scene.active = mode === 'scene';
    document.body.dataset.mode = mode;
    $('view').hidden = scene.active;
    $('scene').hidden = !scene.active;
    $('scene-controls').hidden = !scene.active;
    $('scene-info').hidden = !scene.active;
    for (const [id, on] of [['mode-clip', !scene.active], ['mode-scene', scene.active]]) {
      $(id).classList.toggle('active', on);
      $(id).setAttribute('aria-selected', String(on));
    }
  }

  // ------------------------------------------------ models and conditioning

  // The model list: this page's trained model, the server's cached models,
  // and the demo (trained here from synthetic walks when picked).
  async function refreshModels() {
    const sel = $('scene-model');
    const keep = sel.value;
    const options = [[DEMO, 'demo: 8 synthetic walks (stride small/big)']];
    const own = page.state.model;
    if (own) options.push([own.id, `this page's model ${own.id.slice(0, 10)}…`]);
    if (page.endpointAvailable('get /v1/models')) {
      try {
        const list = await page.api('GET', '/v1/models');
        for (const m of list.models || []) {
          if (own && m.model_id === own.id) continue;
          if (scene.demo && m.model_id === scene.demo.id) continue;
          options.push([m.model_id, `${m.model_id.slice(0, 10)}… ${m.motions} clips${m.features.length ? `, ${m.features.join(', ')}` : ''}`]);
        }
      } catch {
        // Without the list the demo and this page's model remain.
      }
    }
    sel.textContent = '';
    for (const [value, label] of options) {
      const o = document.createElement('option');
      o.value = value;
      o.textContent = label;
      sel.append(o);
    }
    // Keep the user's pick; else this page's model, else a cached one, else the demo.
    const values = options.map((o) => o[0]);
    sel.value = values.includes(keep) ? keep : own ? own.id : values[1] || DEMO;
  }

  // Eight walks, four small and four big strides, with cycles of 30 to 36
  // frames, so the walkers differ in cycle length as well as in style.
  async function trainDemo() {
    const motions = [];
    for (let seed = 1; seed <= 4; seed++) {
      for (const [stride, amplitude] of [['small', 0.7], ['big', 1.3]]) {
        const bvh = await page.api('GET', '/v1/synth', {
          query: { frames: 120, noise_deg: 0.5, seed, amplitude_scale: amplitude, period_frames: 28 + 2 * seed },
        });
        motions.push({ name: `${stride}${seed}`, bvh: page.clipFrom(bvh), labels: { stride } });
      }
    }
    const data = await page.api('POST', '/v1/analyze', { json: { motions } });
    scene.demo = { id: data.model_id, features: data.features || {} };
    scene.models.set(data.model_id, scene.demo.features);
    return data.model_id;
  }

  async function modelFeatures(id) {
    if (scene.models.has(id)) return scene.models.get(id);
    const own = page.state.model;
    const features = own && own.id === id ? own.features : (await page.api('GET', `/v1/models/${encodeURIComponent(id)}`)).features || {};
    scene.models.set(id, features);
    return features;
  }

  async function currentModelId() {
    const v = $('scene-model').value;
    if (v !== DEMO) return v;
    return scene.demo ? scene.demo.id : trainDemo();
  }

  function fillConditions(features) {
    const attr = $('scene-attribute');
    const keep = attr.value;
    attr.textContent = '';
    for (const name of ['', ...Object.keys(features)]) {
      const o = document.createElement('option');
      o.value = name;
      o.textContent = name || 'none';
      attr.append(o);
    }
    attr.value = Object.keys(features).includes(keep) ? keep : '';
    fillToward(features);
  }

  function fillToward(features) {
    const f = features[$('scene-attribute').value];
    const sel = $('scene-toward');
    const keep = sel.value;
    sel.textContent = '';
    const groups = f ? [f.positive, ...Object.keys(f.groups || {}).filter((g) => g !== f.positive)] : [];
    for (const g of groups) {
      const o = document.createElement('option');
      o.value = g;
      o.textContent = g;
      sel.append(o);
    }
    if (groups.includes(keep)) sel.value = keep;
    sel.disabled = groups.length === 0;
  }

  // ------------------------------------------------ walkers

  function requestBody(modelId) {
    const body = { model_id: modelId, count: Number($('scene-count').value), seed: Number($('scene-seed').value) || 0, cycles: CYCLES, features: [] };
    const attribute = $('scene-attribute').value;
    if (attribute && $('scene-toward').value) {
      body.features.push({
        attribute,
        toward: $('scene-toward').value,
        amount: Number($('scene-amount').value),
        spread: Number($('scene-spread').value),
      });
    }
    return body;
  }

  async function requestWalkers() {
    const seq = ++scene.seq;
    let modelId = await currentModelId();
    scene.features = await modelFeatures(modelId);
    fillConditions(scene.features);
    let body = requestBody(modelId);
    let data;
    try {
      data = await page.api('POST', '/v1/variations', { json: body });
    } catch (e) {
      if (!(e instanceof page.ApiProblem && e.status === 404)) throw e;
      // The cache forgot the model: send this page's exported model, or retrain the demo.
      const own = page.state.model;
      if (own && own.id === modelId && own.exported) {
        body = { ...body, model_id: undefined, model: own.exported };
      } else if (scene.demo && scene.demo.id === modelId) {
        modelId = await trainDemo();
        body = { ...body, model_id: modelId };
      } else {
        throw e;
      }
      data = await page.api('POST', '/v1/variations', { json: body });
    }
    if (seq !== scene.seq) return; // a newer request is on its way
    scene.lastRequest = { ...body, model: undefined };
    setWalkers(data.variations || []);
    scene.answers += 1;
    showVariationsReport(data.variations || []);
  }

  function anklesOf(report) {
    const feet = report && report.ground && report.ground.contacts && report.ground.contacts.feet;
    return Array.isArray(feet) ? feet.map((f) => f.ankle_joint) : [];
  }

  function setWalkers(variations) {
    const walkers = variations.map((v, index) => {
      const clip = parseBvh(v.bvh);
      return { id: `v${scene.seq}-${index}`, index, text: v.bvh, report: v.report, prepared: prepareWalker(clip, { ankles: anklesOf(v.report) }), t0: scene.time, uOffset: 0, lane: 0 };
    });
    scene.tall = Math.max(1, ...walkers.map((w) => w.prepared.framing.height));
    scene.laneSpacing = 0.6 * scene.tall;
    scene.pathLength = Math.max(3 * scene.tall, 1.3 * Math.max(0, ...walkers.map((w) => Math.abs(w.prepared.loopTravel))));
    walkers.forEach((w, i) => {
      w.lane = (i - (walkers.length - 1) / 2) * scene.laneSpacing;
      w.uOffset = -scene.pathLength / 3;
    });
    // One floor for everyone: the lowest foot point of any walker.
    scene.floor = walkers.length ? Math.min(...walkers.map((w) => w.prepared.lowest)) : null;
    scene.walkers = walkers;
    scene.waveWalker = null;
    scene.chosen = Math.min(scene.chosen, Math.max(0, walkers.length - 1));
    const sel = $('scene-walker');
    sel.textContent = '';
    for (const w of walkers) {
      const o = document.createElement('option');
      o.value = String(w.index);
      o.textContent = `#${w.index + 1}`;
      sel.append(o);
    }
    sel.value = String(scene.chosen);
    const frames = walkers.map((w) => w.report.cycle_frames);
    $('scene-info').textContent = walkers.length
      ? `${walkers.length} walkers, cycles of ${Math.min(...frames)} to ${Math.max(...frames)} frames, ${CYCLES} cycles each; floor at ${scene.floor.toFixed(2)}`
      : 'no walkers';
  }

  function showVariationsReport(variations) {
    const lines = ['variations', `${variations.length} individuals`];
    for (const v of variations) {
      const r = v.report;
      const feats = Object.entries(r.features || {}).map(([a, f]) => `${a} ${f.value.toFixed(2)} SD`).join(', ');
      lines.push(`  #${r.index + 1}: cycle ${r.cycle_frames} frames, phase offset ${r.phase_offset_frames}, speed ${r.speed.value.toFixed(2)} SD${feats ? `, ${feats}` : ''}`);
    }
    $('report').textContent = lines.join('\n');
  }

  // Where a walker is on its path right now (unwrapped, file units).
  function pathPosition(w) {
    const { frame, loops } = loopFrame(w.prepared.clip, scene.time - w.t0);
    return { frame, u: w.uOffset + loops * w.prepared.loopTravel + w.prepared.toPath(w.prepared.centres[frame] || [0, 0, 0])[0] };
  }

  // A synthetic wave on the walker's skeleton (the one whose joint names match).
  async function waveFor(clip) {
    const names = clip.joints.map((j) => j.name).join(' ');
    let fallback = null;
    for (const skeleton of ['bandai', 'cmu']) {
      if (!scene.waveClips.has(skeleton)) {
        const text = page.clipFrom(await page.api('GET', '/v1/synth', { query: { motion: 'wave-right-hand', skeleton } }));
        scene.waveClips.set(skeleton, { text, names: parseBvh(text).joints.map((j) => j.name).join(' ') });
      }
      const wave = scene.waveClips.get(skeleton);
      if (wave.names === names) return wave.text;
      fallback = fallback || wave.text;
    }
    return fallback; // the server says why it does not fit
  }

  async function onWave() {
    const walkers = scene.walkers;
    const w = walkers[Number($('scene-walker').value)];
    if (!w) throw new Error('no walker to connect: ask for walkers first');
    const wave = await waveFor(w.prepared.clip);
    const data = await page.api('POST', '/v1/connect', { json: { first: w.text, second: wave } });
    if (scene.walkers !== walkers) return; // new walkers came meanwhile
    const text = page.clipFrom(data);
    const here = pathPosition(w).u;
    const prepared = prepareWalker(parseBvh(text), { ankles: anklesOf(data.report).length ? anklesOf(data.report) : anklesOf(w.report), seamless: false });
    // Carry on from where the walker is: its walk, then the wave, then again.
    Object.assign(w, { id: `wave${++scene.waves}-${w.index}`, text, prepared, t0: scene.time, uOffset: here });
    scene.waveWalker = w.index;
    page.showReport('connect', data);
  }

  // ------------------------------------------------ drawing

  function draw() {
    const canvas = $('scene');
    const ctx = canvas.getContext('2d');
    const W = canvas.width;
    const H = canvas.height;
    ctx.clearRect(0, 0, W, H);
    const walkers = scene.walkers;
    const half = scene.pathLength / 2;
    const wEdge = (Math.max(1, walkers.length) / 2) * scene.laneSpacing;
    const cam = sceneCamera({ uMin: -half, uMax: half, wMin: -wEdge, wMax: wEdge, tall: scene.tall }, W, H);
    scene.camera = cam;
    // The floor: one plane, lane lines along the paths and cross lines every half body height.
    ctx.fillStyle = '#efece4';
    ctx.beginPath();
    for (const [u, w] of [[-half, -wEdge], [half, -wEdge], [half, wEdge], [-half, wEdge]]) ctx.lineTo(...cam.project([u, 0, w]));
    ctx.closePath();
    ctx.fill();
    ctx.strokeStyle = '#d5d0c4';
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let k = 0; k <= walkers.length; k++) {
      const w = -wEdge + k * scene.laneSpacing;
      ctx.moveTo(...cam.project([-half, 0, w]));
      ctx.lineTo(...cam.project([half, 0, w]));
    }
    const step = scene.tall / 2;
    for (let u = -Math.floor(half / step) * step; u <= half; u += step) {
      ctx.moveTo(...cam.project([u, 0, -wEdge]));
      ctx.lineTo(...cam.project([u, 0, wEdge]));
    }
    ctx.stroke();
    if (!walkers.length) {
      ctx.fillStyle = '#9aa0a6';
      ctx.font = '16px system-ui, sans-serif';
      ctx.textAlign = 'center';
      ctx.fillText('no walkers yet', W / 2, H / 2);
    }
    // Each walker's pose in scene coordinates, drawn far to near.
    const shown = walkers.map((w) => {
      const { frame, u } = pathPosition(w);
      // Move the whole body so its centre sits at its wrapped place on the path.
      const along = wrapPath(u, scene.pathLength) - w.prepared.toPath(w.prepared.centres[frame] || [0, 0, 0])[0];
      const pose = forwardKinematics(w.prepared.clip, frame);
      const place = (p) => {
        const [pu, pw] = w.prepared.toPath(p);
        return [pu + along, p[1] - scene.floor, pw + w.lane];
      };
      const root = place(w.prepared.centres[frame] || [0, 0, 0]);
      return { w, frame, u: wrapPath(u, scene.pathLength), pose, place, root, depth: cam.depth([root[0], 0, root[2]]) };
    });
    for (const s of [...shown].sort((a, b) => a.depth - b.depth)) drawWalker(ctx, cam, s);
    const data = canvas.dataset;
    data.walkers = String(shown.length);
    data.frames = shown.map((s) => s.frame).join(',');
    data.positions = shown.map((s) => s.u.toFixed(2)).join(',');
    data.floor = scene.floor === null ? '' : String(scene.floor);
    data.lowest = walkers.map((w) => String(w.prepared.lowest)).join(',');
    data.clips = walkers.map((w) => `${w.id}:${w.prepared.clip.frames}`).join(',');
    data.cycles = walkers.map((w) => w.report.cycle_frames).join(',');
    data.waveWalker = scene.waveWalker === null ? '' : String(scene.waveWalker);
    scene.shown = shown;
  }

  function drawWalker(ctx, cam, { w, pose, place, root }) {
    const { clip, framing } = w.prepared;
    const px = (p) => cam.project(place(p));
    if (w.index === scene.chosen) {
      const [cx, cy] = cam.project([root[0], 0, root[2]]);
      ctx.fillStyle = 'rgba(43,108,176,0.25)';
      ctx.beginPath();
      ctx.ellipse(cx, cy, 0.25 * scene.tall * cam.scale, 0.1 * scene.tall * cam.scale, 0, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.lineCap = 'round';
    ctx.lineWidth = Math.max(1.5, cam.scale * scene.tall * 0.012);
    const segment = (a, b, side) => {
      ctx.strokeStyle = page.colours[side];
      ctx.beginPath();
      ctx.moveTo(...px(a));
      ctx.lineTo(...px(b));
      ctx.stroke();
    };
    for (const [a, b] of framing.bones) segment(pose.joints[a], pose.joints[b], page.sideOf(clip.joints[b].name));
    clip.joints.forEach((j, i) => {
      if (pose.ends[i]) segment(pose.joints[i], pose.ends[i], page.sideOf(j.name));
    });
    const [hx, hy] = cam.project([root[0], root[1] + 0.62 * scene.tall, root[2]]);
    ctx.fillStyle = w.index === scene.waveWalker ? '#b42318' : '#6b7077';
    ctx.font = '11px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.fillText(`#${w.index + 1}`, hx, hy);
  }

  function tick(now) {
    if (scene.last !== null && page.state.playing) scene.time += (now - scene.last) / 1000;
    scene.last = now;
    if (scene.active) draw();
    requestAnimationFrame(tick);
  }

  // ------------------------------------------------ wiring

  let timer = null;
  const schedule = () => {
    clearTimeout(timer);
    timer = setTimeout(() => page.run(requestWalkers), 300);
  };
  $('mode-clip').addEventListener('click', () => setMode('clip'));
  $('mode-scene').addEventListener('click', () =>
    page.run(async () => {
      setMode('scene');
      if (!scene.walkers.length) {
        await refreshModels();
        await requestWalkers();
      }
    }),
  );
  $('scene-model').addEventListener('change', schedule);
  $('scene-model').addEventListener('focus', () => refreshModels().catch(() => {}));
  for (const [id, label] of [['scene-count', 'scene-count-label'], ['scene-amount', 'scene-amount-label'], ['scene-spread', 'scene-spread-label']]) {
    $(id).addEventListener('input', () => {
      $(label).textContent = $(id).value;
      schedule();
    });
  }
  $('scene-seed').addEventListener('change', schedule);
  $('scene-attribute').addEventListener('change', () => {
    fillToward(scene.features || {});
    schedule();
  });
  $('scene-toward').addEventListener('change', schedule);
  $('scene-walker').addEventListener('change', () => {
    scene.chosen = Number($('scene-walker').value);
  });
  $('scene-wave').addEventListener('click', () => page.run(onWave));
  // A click picks the walker nearest to it.
  $('scene').addEventListener('click', (ev) => {
    const canvas = $('scene');
    const r = canvas.getBoundingClientRect();
    const x = ((ev.clientX - r.left) * canvas.width) / r.width;
    const y = ((ev.clientY - r.top) * canvas.height) / r.height;
    let best = null;
    for (const s of scene.shown || []) {
      const [sx, sy] = scene.camera.project(s.root);
      const d = Math.hypot(sx - x, sy - y);
      if (!best || d < best.d) best = { d, index: s.w.index };
    }
    if (best) {
      scene.chosen = best.index;
      $('scene-walker').value = String(best.index);
    }
  });
  setMode('clip');
  requestAnimationFrame(tick);
}
