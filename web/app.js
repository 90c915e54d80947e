// The preview page: clips in, API calls out, a skeleton on a canvas.
// No framework and nothing fetched from outside the service itself.
import { parseBvh, forwardKinematics, clipFraming, bodyCentre, formatLabels, parseLabels, toePoint } from './bvh.js';
import { initScene } from './scene.js';

const $ = (id) => document.getElementById(id);

const state = {
  clips: [], // {id, name, text, clip, labels, train, framing}
  shownId: null,
  nextId: 1,
  playing: true,
  frame: 0,
  clock: { last: null, acc: 0 },
  model: null, // {id, features, components, exported}
  endpoints: null, // Set of "method path" the server documents, or null when unknown
  emphasizeSeq: 0,
  busy: 0,
};

// Hooks for the browser test and for curious users in the console.
window.motionsmithPreview = { state, emphasizeAnswers: 0, lastEmphasizeBvh: null };

// ---------------------------------------------------------------- API

class ApiProblem extends Error {
  constructor(status, title, detail, extra) {
    super(`${title}${detail ? `: ${detail}` : ''}`);
    this.status = status;
    this.title = title;
    this.detail = detail;
    this.extra = extra || {};
  }
}

async function api(method, path, { json, query } = {}) {
  const url = new URL(path, window.location.href);
  for (const [k, v] of Object.entries(query || {})) {
    if (v !== undefined && v !== null && v !== '') url.searchParams.set(k, String(v));
  }
  const headers = { Accept: 'application/json, text/plain;q=0.9' };
  const token = $('token').value.trim();
  if (token) headers.Authorization = `Bearer ${token}`;
  const init = { method, headers };
  if (json !== undefined) {
    headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(json);
  }
  state.busy += 1;
  document.body.dataset.busy = String(state.busy);
  try {
    let res;
    try {
      res = await fetch(url, init);
    } catch (e) {
      throw new ApiProblem(0, 'Network error', `${method} ${url.pathname}: ${e.message}`);
    }
    const type = res.headers.get('content-type') || '';
    const body = await res.text();
    if (!res.ok) {
      if (res.status === 404 && !/^\/v1\/(models|emphasize|score|variations)/.test(url.pathname)) markMissing(method, url.pathname);
      let doc = null;
      if (type.includes('json')) {
        try {
          doc = JSON.parse(body);
        } catch {
          doc = null;
        }
      }
      if (doc && (doc.title || doc.detail)) {
        throw new ApiProblem(res.status, doc.title || `HTTP ${res.status}`, doc.detail || '', doc);
      }
      if (res.status === 404) {
        throw new ApiProblem(404, 'Not available', `this server does not offer ${method} ${url.pathname} yet`);
      }
      throw new ApiProblem(res.status, `HTTP ${res.status}`, body.slice(0, 300));
    }
    if (type.includes('json')) return JSON.parse(body);
    return body;
  } finally {
    state.busy -= 1;
    document.body.dataset.busy = String(state.busy);
  }
}

// Disable buttons whose endpoint the server does not document, so a
// half-built server still gives a usable page.
async function discoverEndpoints() {
  try {
    const doc = await api('GET', '/openapi.json');
    const set = new Set();
    for (const [path, ops] of Object.entries(doc.paths || {})) {
      for (const m of Object.keys(ops)) set.add(`${m.toLowerCase()} ${path}`);
    }
    state.endpoints = set;
    document.body.dataset.endpoints = 'known';
  } catch {
    state.endpoints = null;
    document.body.dataset.endpoints = 'unknown';
  }
  refreshButtons();
}

function markMissing(method, path) {
  if (!state.endpoints) state.endpoints = new Set(['*']);
  state.endpoints.delete(`${method.toLowerCase()} ${path}`);
  state.missing = state.missing || new Set();
  state.missing.add(`${method.toLowerCase()} ${path}`);
  refreshButtons();
}

function endpointAvailable(key) {
  if (state.missing && state.missing.has(key)) return false;
  if (!state.endpoints || state.endpoints.has('*')) return true;
  return state.endpoints.has(key);
}

function refreshButtons() {
  const shown = currentClip();
  for (const b of document.querySelectorAll('button[data-endpoint]')) {
    const ok = endpointAvailable(b.dataset.endpoint);
    const needsClip = ['extract', 'loop', 'connect'].includes(b.id);
    b.disabled = !ok || (needsClip && !shown) || (b.id === 'connect' && state.clips.length < 2);
    b.title = ok ? '' : `${b.dataset.endpoint.toUpperCase()} is not available on this server`;
  }
  $('download').disabled = !shown;
  $('download-glb').disabled = !shown || !endpointAvailable('post /v1/inspect');
}

// ---------------------------------------------------------------- errors and reports

function showError(err) {
  const box = $('error');
  if (err instanceof ApiProblem) {
    const where = err.extra.line ? ` (line ${err.extra.line}${err.extra.column ? `, column ${err.extra.column}` : ''})` : '';
    box.textContent = `${err.status ? `${err.status} ` : ''}${err.title}${err.detail ? `\n${err.detail}` : ''}${where}`;
  } else {
    box.textContent = String(err && err.message ? err.message : err);
  }
  box.hidden = false;
}

function clearError() {
  $('error').hidden = true;
  $('error').textContent = '';
}

function fmt(x, digits = 4) {
  return typeof x === 'number' && Number.isFinite(x) ? Number(x.toPrecision(digits)).toString() : String(x);
}

function scoresText(scores) {
  if (!scores || typeof scores !== 'object') return [];
  return Object.entries(scores).map(([m, s]) => `  ${m.padEnd(9)} C = ${fmt(s && s.c)}   D = ${fmt(s && s.d)}`);
}

function reportText(kind, data) {
  const r = (data && data.report) || {};
  const lines = [];
  if (kind === 'extract-cycle') {
    lines.push(`one cycle: frames ${r.start_frame} .. ${r.start_frame + r.period_frames} (period ${r.period_frames} frames, ${fmt(r.period_s)} s)`);
    lines.push(`autocorrelation peak ${fmt(r.score)} over ${Array.isArray(r.channels_used) ? r.channels_used.length : r.channels_used} channels`);
  } else if (kind === 'loop') {
    lines.push(`method: ${r.method}`);
    lines.push(...scoresText(r.scores));
  } else if (kind === 'connect') {
    lines.push(`method: ${r.method}, m = ${r.m} correction frames, seam at frame ${r.seam_frame}`);
    lines.push(...scoresText(r.scores));
  } else if (kind === 'analyze') {
    lines.push(`model ${data.model_id}: ${data.motions} clips, ${data.frames} frames, ${data.variables} variables`);
    const evr = data.explained_variance_ratio || [];
    lines.push(`explained variance: ${evr.slice(0, 8).map((v, i) => `#${i + 1} ${(100 * v).toFixed(1)}%`).join('  ')}`);
    for (const [attr, f] of Object.entries(data.features || {})) {
      lines.push(`feature ${attr}: component ${f.component} toward ${f.positive}, AUC ${fmt(f.auc, 3)}, axis AUC ${fmt(f.axis_auc, 3)}`);
    }
    for (const s of data.scores || []) {
      lines.push(`  ${String(s.name).padEnd(18)} ${(s.scores || []).slice(0, 4).map((v) => fmt(v, 3).padStart(9)).join(' ')}`);
    }
  } else if (kind === 'emphasize') {
    const show = (v) => (Array.isArray(v) ? v.slice(0, 6).map((x) => fmt(x, 3)).join(', ') : JSON.stringify(v));
    lines.push(`scores before: ${show(r.scores_before)}`);
    lines.push(`scores after:  ${show(r.scores_after)}`);
    const after = r.features_after || {};
    for (const [attr, f] of Object.entries(after)) {
      const b = (r.features_before || {})[attr];
      const was = b && typeof b.value === 'number' ? `${fmt(b.value, 3)} -> ` : '';
      lines.push(`${attr}: ${was}${fmt(f.value, 3)} SD toward ${f.toward} (nearest group: ${f.group})`);
    }
  }
  const g = r.ground && r.ground.contacts && r.ground.contacts.measures;
  if (g) {
    const lock = r.ground.foot_lock;
    const was = lock ? ` (before foot locking ${fmt(lock.before.slide_per_contact_frame, 3)})` : '';
    lines.push(`feet: slide ${fmt(g.slide_per_contact_frame, 3)} per contact frame${was}, deepest toe ${fmt(g.deepest_toe_below_floor, 3)} below the floor`);
  }
  const raw = kind === 'analyze' ? { ...data, scores: undefined } : r;
  // Number arrays on one line each, so score vectors stay readable.
  const json = JSON.stringify(raw, null, 2).replace(/\[\s*([-+0-9.eE,\s]*?)\s*\]/g, (_, xs) => `[${xs.split(/,\s*/).join(', ')}]`);
  lines.push('', json);
  return lines.join('\n');
}

function showReport(kind, data) {
  $('report').textContent = `${kind}\n${reportText(kind, data)}`;
}

// ---------------------------------------------------------------- clips

function addClip(name, text, { labels = {}, train = false, show = true, role = null, ground = null } = {}) {
  const clip = parseBvh(text);
  if (role) state.clips = state.clips.filter((c) => c.role !== role);
  const entry = { id: state.nextId++, name, text, clip, labels, train, role, framing: clipFraming(clip), ground: null };
  state.clips.push(entry);
  setGround(entry, ground);
  if (!entry.ground) fetchGround(entry);
  if (show) showClip(entry.id);
  renderClips();
  return entry;
}

// ---------------------------------------------------------------- ground contact

// Keeps a report's `ground.contacts` with the clip, and where each contact
// began (its footprint on the floor, from forward kinematics).
function setGround(entry, ground) {
  const contacts = ground && ground.contacts;
  if (!contacts || !Array.isArray(contacts.feet)) return;
  const { clip } = entry;
  const feet = [];
  for (const foot of contacts.feet) {
    const ankle = clip.joints.findIndex((j) => j.name === foot.ankle_joint);
    if (ankle < 0) continue;
    const toe = toePoint(clip, ankle);
    const points = [
      { ranges: foot.ankle_contacts || [], at: (pose) => pose.joints[ankle] },
      { ranges: foot.toe_contacts || [], at: toe },
    ];
    for (const p of points) {
      p.prints = p.ranges
        .filter(([a]) => a < clip.frames)
        .map(([a, b]) => ({ from: a, to: b, at: p.at(forwardKinematics(clip, a)) }))
        .filter((f) => f.at);
    }
    feet.push({ side: foot.side, points });
  }
  entry.ground = { measures: contacts.measures || {}, floor: contacts.floor, feet, unit: contacts.thresholds };
  if (entry.id === state.shownId) showGroundInfo(entry);
}

// Clips that came without a report (uploads, synthetic walks) get their
// contacts from POST /v1/evaluate, quietly: the clip works without them.
async function fetchGround(entry) {
  if (state.endpoints && !state.endpoints.has('post /v1/evaluate')) return;
  try {
    const data = await api('POST', '/v1/evaluate', { json: { bvh: entry.text } });
    setGround(entry, data && data.ground);
  } catch {
    // No contacts for this clip; the info line says nothing about the feet.
  }
}

function showGroundInfo(c) {
  const box = $('ground-info');
  const m = c && c.ground && c.ground.measures;
  if (!m || typeof m.slide_per_contact_frame !== 'number') {
    box.textContent = '';
    return;
  }
  box.textContent = `feet: slide ${fmt(m.slide_per_contact_frame, 3)} per contact frame, ` +
    `${(100 * m.sliding_share).toFixed(0)}% of contact frames sliding, ` +
    `deepest toe ${fmt(m.deepest_toe_below_floor, 3)} below the floor, ` +
    `${m.planted_every_cycle ? 'every toe plants in every cycle' : 'a toe never stops in some cycle'}`;
}

// Footprints of every contact, and a mark under each point touching now.
function drawContacts(ctx, c, sx, groundPx) {
  const canvas = ctx.canvas;
  let prints = 0;
  let touching = 0;
  if (c.ground) {
    for (const foot of c.ground.feet) {
      const colour = COLOURS[foot.side] || COLOURS.centre;
      for (const p of foot.points) {
        for (const print of p.prints) {
          const now = state.frame >= print.from && state.frame < print.to;
          const x = sx(print.at);
          ctx.fillStyle = colour;
          ctx.globalAlpha = now ? 1 : 0.3;
          ctx.fillRect(x - (now ? 5 : 3), groundPx - (now ? 3 : 1.5), now ? 10 : 6, now ? 6 : 3);
          prints += 1;
          if (now) touching += 1;
        }
      }
    }
    ctx.globalAlpha = 1;
  }
  canvas.dataset.footprints = String(prints);
  canvas.dataset.touching = String(touching);
}

function currentClip() {
  return state.clips.find((c) => c.id === state.shownId) || null;
}

function showClip(id) {
  state.shownId = id;
  const c = currentClip();
  state.frame = 0;
  state.clock.acc = 0;
  if (c) {
    const slider = $('frame');
    slider.max = String(Math.max(0, c.clip.frames - 1));
    slider.value = '0';
    const fps = 1 / c.clip.frameTime;
    $('clip-info').textContent = `${c.name}: ${c.clip.joints.length} joints, ${c.clip.channelCount} channels, ` +
      `${c.clip.frames} frames at ${fmt(fps, 4)} fps (${fmt(c.clip.frames * c.clip.frameTime, 4)} s)`;
  }
  showGroundInfo(c);
  renderClips();
}

function renderClips() {
  const ul = $('clips');
  ul.textContent = '';
  for (const c of state.clips) {
    const li = document.createElement('li');
    li.dataset.id = String(c.id);
    if (c.id === state.shownId) li.className = 'shown';
    const tick = document.createElement('input');
    tick.type = 'checkbox';
    tick.checked = c.train;
    tick.title = 'use for training';
    tick.addEventListener('change', () => {
      c.train = tick.checked;
    });
    const name = document.createElement('span');
    name.className = 'name';
    name.textContent = `${c.name} (${c.clip.frames} f)`;
    name.title = 'show this clip';
    name.addEventListener('click', () => showClip(c.id));
    const del = document.createElement('button');
    del.className = 'small';
    del.textContent = '×';
    del.title = 'remove';
    del.addEventListener('click', () => {
      state.clips = state.clips.filter((x) => x !== c);
      if (state.shownId === c.id) state.shownId = state.clips.length ? state.clips[state.clips.length - 1].id : null;
      showClip(state.shownId);
    });
    const labels = document.createElement('input');
    labels.type = 'text';
    labels.className = 'labels';
    labels.placeholder = 'labels: gender=female, age=old';
    labels.value = formatLabels(c.labels);
    labels.addEventListener('change', () => {
      try {
        c.labels = parseLabels(labels.value);
        labels.style.borderColor = '';
        clearError();
      } catch (e) {
        labels.style.borderColor = 'var(--error)';
        showError(e);
      }
    });
    li.append(tick, name, del, labels);
    ul.append(li);
  }
  const sel = $('connect-second');
  const keep = sel.value;
  sel.textContent = '';
  for (const c of state.clips) {
    if (c.id === state.shownId) continue;
    const o = document.createElement('option');
    o.value = String(c.id);
    o.textContent = c.name;
    sel.append(o);
  }
  if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
  refreshButtons();
}

async function run(action) {
  clearError();
  try {
    await action();
  } catch (e) {
    showError(e);
  }
}

function clipFrom(answer) {
  if (typeof answer === 'string') return answer;
  if (answer && typeof answer.bvh === 'string') return answer.bvh;
  throw new Error('the answer holds no BVH');
}

// ---------------------------------------------------------------- operations

async function onUpload() {
  const files = [...$('file').files];
  for (const f of files) {
    const text = await f.text();
    try {
      addClip(f.name.replace(/\.bvh$/i, ''), text, { train: true });
    } catch (e) {
      throw new Error(`${f.name}: ${e.message}`);
    }
  }
  $('file').value = '';
}

async function onSynth() {
  const labels = parseLabels($('synth-labels').value);
  const q = {
    skeleton: $('synth-skeleton').value,
    motion: $('synth-motion').value,
    period_frames: $('synth-period').value,
    frames: $('synth-frames').value,
    lead_in_frames: $('synth-leadin').value,
    seed: $('synth-seed').value,
    speed: $('synth-speed').value,
    amplitude_scale: $('synth-amplitude').value,
    noise_deg: $('synth-noise').value,
  };
  const answer = await api('GET', '/v1/synth', { query: q });
  addClip(`synth-${q.motion}-${q.skeleton}-s${q.seed}`, clipFrom(answer), { labels, train: true });
  $('synth-seed').value = String(Number(q.seed || 0) + 1);
}

function optionalNumber(id) {
  const v = $(id).value.trim();
  return v === '' ? undefined : Number(v);
}

async function onExtract() {
  const c = currentClip();
  const data = await api('POST', '/v1/extract-cycle', { json: { bvh: c.text, epsilon: optionalNumber('epsilon') } });
  addClip(`${c.name} · cycle`, clipFrom(data), { labels: c.labels, ground: data.report && data.report.ground });
  showReport('extract-cycle', data);
}

async function onLoop() {
  const c = currentClip();
  const body = {
    bvh: c.text,
    method: $('loop-method').value,
    cycles: optionalNumber('loop-cycles'),
    extract_cycle: $('loop-extract').checked,
  };
  const data = await api('POST', '/v1/loop', { json: body });
  addClip(`${c.name} · loop`, clipFrom(data), { labels: c.labels, ground: data.report && data.report.ground });
  showReport('loop', data);
}

async function onConnect() {
  const a = currentClip();
  const b = state.clips.find((c) => String(c.id) === $('connect-second').value);
  if (!b) throw new Error('pick a second clip to connect');
  const data = await api('POST', '/v1/connect', { json: { first: a.text, second: b.text, method: $('connect-method').value } });
  addClip(`${a.name} + ${b.name}`, clipFrom(data), { ground: data.report && data.report.ground });
  showReport('connect', data);
}

async function onTrain() {
  const picked = state.clips.filter((c) => c.train);
  if (picked.length < 2) throw new Error('tick at least two clips to train a model');
  const names = new Set();
  const motions = picked.map((c) => {
    let name = c.name;
    for (let k = 2; names.has(name); k++) name = `${c.name} (${k})`;
    names.add(name);
    return { name, bvh: c.text, labels: c.labels };
  });
  const data = await api('POST', '/v1/analyze', {
    json: { motions, cycle: $('train-cycle').value, centering: $('train-centering').value },
  });
  state.model = { id: data.model_id, features: data.features || {}, components: data.components || [], exported: null };
  $('model-info').textContent = `model ${String(data.model_id).slice(0, 16)} from ${motions.length} clips`;
  showReport('analyze', data);
  buildSliders(data);
  // Keep the exported model so an emphasis still works when the cache (or
  // another replica) no longer knows the id.
  if (endpointAvailable(`get /v1/models/{id}/export`)) {
    api('GET', `/v1/models/${encodeURIComponent(data.model_id)}/export`)
      .then((m) => {
        if (state.model && state.model.id === data.model_id) state.model.exported = m;
      })
      .catch(() => {});
  }
  showPlots(data).catch(() => {});
  await emphasizeNow();
}

// The model's SVG plots, fetched (so a bearer token goes along) and shown
// from blob URLs; only those the server offers.
async function showPlots(data) {
  const box = $('plots');
  for (const img of box.querySelectorAll('img')) URL.revokeObjectURL(img.src);
  box.textContent = '';
  const id = encodeURIComponent(data.model_id);
  const [attr, feature] = Object.entries(data.features || {})[0] || [];
  const comp = feature ? feature.component : 1;
  const wanted = [
    ['scree', 'explained variance per component', {}],
    ['scores', attr ? `clip scores, components 1 and ${comp === 1 ? 2 : comp}, by ${attr}` : 'clip scores, components 1 and 2', attr ? { x: 1, y: comp === 1 ? 2 : comp, attribute: attr } : {}],
    ['importance', `joint-axis importance of component ${comp}`, { component: comp }],
    ['group-means', attr ? `group means by ${attr}` : 'group means', attr ? { attribute: attr } : {}],
  ];
  let shown = 0;
  for (const [kind, caption, query] of wanted) {
    if (!endpointAvailable(`get /v1/models/{id}/plots/${kind}.svg`)) continue;
    if (kind === 'group-means' && !attr) continue;
    try {
      let svg;
      try {
        svg = await api('GET', `/v1/models/${id}/plots/${kind}.svg`, { query });
      } catch (e) {
        // A model may not keep the clips' labels: then plot the scores uncoloured.
        if (!(kind === 'scores' && e instanceof ApiProblem && e.status === 422)) throw e;
        svg = await api('GET', `/v1/models/${id}/plots/${kind}.svg`, { query: { x: query.x, y: query.y } });
        wanted.find((w) => w[0] === 'scores')[1] = `clip scores, components ${query.x || 1} and ${query.y || 2}`;
      }
      if (!state.model || state.model.id !== data.model_id) return;
      const fig = document.createElement('figure');
      const img = document.createElement('img');
      img.alt = caption;
      img.dataset.kind = kind;
      img.src = URL.createObjectURL(new Blob([svg], { type: 'image/svg+xml' }));
      const cap = document.createElement('figcaption');
      cap.textContent = wanted.find((w) => w[0] === kind)[1];
      fig.append(img, cap);
      box.append(fig);
      shown += 1;
    } catch {
      // A plot that fails leaves the rest of the page working.
    }
  }
  $('plots-box').hidden = shown === 0;
}

function sliderRow(key, label, min, max, step, value) {
  const row = document.createElement('label');
  row.className = 'slider';
  const name = document.createElement('span');
  name.textContent = label;
  const input = document.createElement('input');
  input.type = 'range';
  input.min = String(min);
  input.max = String(max);
  input.step = String(step);
  input.value = String(value);
  input.dataset.key = key;
  const out = document.createElement('span');
  out.className = 'value';
  out.textContent = fmt(value, 3);
  input.addEventListener('input', () => {
    out.textContent = fmt(Number(input.value), 3);
    scheduleEmphasize();
  });
  row.append(name, input, out);
  return row;
}

function buildSliders(data) {
  const box = $('sliders');
  box.textContent = '';
  for (const [attr, f] of Object.entries(data.features || {})) {
    box.append(sliderRow(`feature:${attr}`, `${attr} → ${f.positive}`, -3, 3, 0.25, 0));
  }
  for (const comp of (data.components || []).slice(0, 3)) {
    box.append(sliderRow(`component:${comp.index}`, `component ${comp.index}${comp.feature ? ` (${comp.feature})` : ''}`, -3, 3, 0.25, 0));
  }
  box.append(sliderRow('speed', 'speed ×', 0.5, 2, 0.05, 1));
}

let emphasizeTimer = null;
function scheduleEmphasize() {
  clearTimeout(emphasizeTimer);
  emphasizeTimer = setTimeout(() => run(emphasizeNow), 200);
}

function emphasizeBody() {
  const m = state.model;
  const body = { model_id: m.id, features: [], components: [], speed: 1, mode: $('emph-mode').value, cycles: optionalNumber('emph-cycles') };
  for (const input of document.querySelectorAll('#sliders input[type="range"]')) {
    const v = Number(input.value);
    const [kind, name] = input.dataset.key.split(':');
    if (kind === 'feature' && v !== 0) body.features.push({ attribute: name, toward: m.features[name].positive, amount: v });
    if (kind === 'component' && v !== 0) body.components.push({ index: Number(name), amount: v });
    if (kind === 'speed') body.speed = v;
  }
  if ($('emph-input').value === 'shown') {
    const c = currentClip();
    if (c && c.role !== 'emphasized') body.bvh = c.text;
  }
  return body;
}

async function emphasizeNow() {
  if (!state.model) return;
  if (!endpointAvailable('post /v1/emphasize')) throw new ApiProblem(404, 'Not available', 'this server does not offer POST /v1/emphasize yet');
  const seq = ++state.emphasizeSeq;
  const body = emphasizeBody();
  let data;
  try {
    data = await api('POST', '/v1/emphasize', { json: body });
  } catch (e) {
    if (!(e instanceof ApiProblem && e.status === 404 && state.model.exported)) throw e;
    delete body.model_id;
    body.model = state.model.exported;
    data = await api('POST', '/v1/emphasize', { json: body });
  }
  if (seq !== state.emphasizeSeq) return; // a newer slider position is on its way
  const text = clipFrom(data);
  addClip('emphasized', text, { role: 'emphasized', ground: data.report && data.report.ground });
  window.motionsmithPreview.emphasizeAnswers += 1;
  window.motionsmithPreview.lastEmphasizeBvh = text;
  window.motionsmithPreview.lastEmphasizeRequest = { ...body, bvh: undefined, model: undefined };
  showReport('emphasize', data);
}

// ---------------------------------------------------------------- drawing

const CAMERA_TURN = { side: 0, 'three-quarter': Math.PI / 4, front: Math.PI / 2 };

// Left and right limbs in two colours; names vary ("Hand_L", "LeftArm", "lfemur").
const LIMB = '(femur|tibia|foot|toes|humerus|radius|wrist|hand|clavicle|collar|shoulder|arm|forearm|leg|upleg|hip|thigh|shin|knee|ankle|elbow|thumb|finger|toe)';
const LEFT = [/left/i, /(^|[_.\s-])l$/i, /^l[_.\s-]/i, new RegExp(`^l${LIMB}`, 'i'), /^L[A-Z]/];
const RIGHT = [/right/i, /(^|[_.\s-])r$/i, /^r[_.\s-]/i, new RegExp(`^r${LIMB}`, 'i'), /^R[A-Z]/];

function sideOf(name) {
  if (LEFT.some((re) => re.test(name))) return 'left';
  if (RIGHT.some((re) => re.test(name))) return 'right';
  return 'centre';
}

const COLOURS = { left: '#2b6cb0', right: '#d9822b', centre: '#30343a' };

function draw() {
  const canvas = $('view');
  const ctx = canvas.getContext('2d');
  const W = canvas.width;
  const H = canvas.height;
  ctx.clearRect(0, 0, W, H);
  const c = currentClip();
  if (!c || c.clip.frames === 0) {
    ctx.fillStyle = '#9aa0a6';
    ctx.font = '16px system-ui, sans-serif';
    ctx.textAlign = 'center';
    ctx.fillText('no clip', W / 2, H / 2);
    return;
  }
  const { clip, framing } = c;
  const pose = forwardKinematics(clip, state.frame);
  const centre = bodyCentre(pose, framing.body);
  const turn = CAMERA_TURN[$('camera').value] || 0;
  // Screen-right direction on the ground plane: the walking direction turned by the camera angle.
  const h = framing.heading + turn;
  const rx = Math.sin(h);
  const rz = Math.cos(h);
  const scale = (0.72 * H) / framing.height;
  const groundPx = H * 0.86;
  const sx = (p) => W / 2 + scale * ((p[0] - centre[0]) * rx + (p[2] - centre[2]) * rz);
  const sy = (p) => groundPx - scale * (p[1] - framing.ground);
  const depth = (p) => (p[0] - centre[0]) * rz - (p[2] - centre[2]) * rx;

  // Ground with ticks fixed in the world, so they scroll as the body moves.
  ctx.strokeStyle = '#c9c5bb';
  ctx.lineWidth = 1;
  ctx.beginPath();
  ctx.moveTo(0, groundPx);
  ctx.lineTo(W, groundPx);
  ctx.stroke();
  const spacing = framing.height / 4;
  const u0 = centre[0] * rx + centre[2] * rz;
  const half = W / 2 / scale;
  ctx.beginPath();
  for (let k = Math.floor((u0 - half) / spacing); k <= Math.ceil((u0 + half) / spacing); k++) {
    const x = W / 2 + scale * (k * spacing - u0);
    ctx.moveTo(x, groundPx);
    ctx.lineTo(x, groundPx + 8);
  }
  ctx.stroke();
  ctx.fillStyle = 'rgba(0,0,0,0.08)';
  ctx.beginPath();
  ctx.ellipse(W / 2, groundPx, framing.height * scale * 0.18, 6, 0, 0, 2 * Math.PI);
  ctx.fill();
  drawContacts(ctx, c, sx, groundPx);

  // Bones, far ones first and paler.
  const bones = [];
  for (const [a, b] of framing.bones) bones.push([pose.joints[a], pose.joints[b], sideOf(clip.joints[b].name)]);
  clip.joints.forEach((j, i) => {
    if (pose.ends[i]) bones.push([pose.joints[i], pose.ends[i], sideOf(j.name)]);
  });
  bones.sort((a, b) => depth(b[0]) + depth(b[1]) - depth(a[0]) - depth(a[1]));
  ctx.lineCap = 'round';
  ctx.lineWidth = Math.max(2, scale * framing.height * 0.012);
  for (const [a, b, side] of bones) {
    ctx.strokeStyle = COLOURS[side];
    ctx.globalAlpha = depth(a) + depth(b) > 0 ? 0.55 : 1;
    ctx.beginPath();
    ctx.moveTo(sx(a), sy(a));
    ctx.lineTo(sx(b), sy(b));
    ctx.stroke();
  }
  ctx.globalAlpha = 1;
  ctx.fillStyle = '#30343a';
  for (const [i, p] of pose.joints.entries()) {
    if (!framing.body[i]) continue;
    ctx.beginPath();
    ctx.arc(sx(p), sy(p), 2.5, 0, 2 * Math.PI);
    ctx.fill();
  }
  ctx.fillStyle = '#6b7077';
  ctx.font = '12px system-ui, sans-serif';
  ctx.textAlign = 'left';
  ctx.fillText(`${c.name}  frame ${state.frame}  t = ${(state.frame * clip.frameTime).toFixed(2)} s`, 10, 18);
}

function tick(now) {
  const c = currentClip();
  if (c && c.clip.frames > 0) {
    if (state.playing && state.clock.last !== null) {
      state.clock.acc += (now - state.clock.last) / 1000;
      const steps = Math.floor(state.clock.acc / c.clip.frameTime);
      if (steps > 0) {
        state.clock.acc -= steps * c.clip.frameTime;
        state.frame = (state.frame + steps) % c.clip.frames;
      }
    }
    $('frame').value = String(state.frame);
    $('frame-label').textContent = `${state.frame} / ${c.clip.frames - 1}`;
  } else {
    $('frame-label').textContent = '0 / 0';
  }
  state.clock.last = now;
  draw();
  requestAnimationFrame(tick);
}

function save(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

function fileStem(c) {
  return c.name.replace(/[^\w.-]+/g, '_');
}

function download() {
  const c = currentClip();
  if (!c) return;
  save(new Blob([c.text], { type: 'text/plain' }), `${fileStem(c)}.bvh`);
}

// The shown clip as binary glTF, written by the service (POST /v1/inspect
// with format=glb), lengths scaled to metres by the chosen unit.
async function downloadGlb() {
  const c = currentClip();
  if (!c) return;
  const url = new URL('/v1/inspect', window.location.href);
  url.searchParams.set('format', 'glb');
  url.searchParams.set('unit_scale', $('glb-unit').value);
  const headers = { 'Content-Type': 'application/json', Accept: 'model/gltf-binary' };
  const token = $('token').value.trim();
  if (token) headers.Authorization = `Bearer ${token}`;
  let res;
  try {
    res = await fetch(url, { method: 'POST', headers, body: JSON.stringify({ bvh: c.text }) });
  } catch (e) {
    throw new ApiProblem(0, 'Network error', `POST /v1/inspect: ${e.message}`);
  }
  if (!res.ok) {
    const doc = await res.json().catch(() => null);
    throw new ApiProblem(res.status, (doc && doc.title) || `HTTP ${res.status}`, (doc && doc.detail) || '', doc);
  }
  save(await res.blob(), `${fileStem(c)}.glb`);
}

// ---------------------------------------------------------------- wiring

function init() {
  $('token').value = sessionStorage.getItem('motionsmith-token') || '';
  $('token').addEventListener('change', () => sessionStorage.setItem('motionsmith-token', $('token').value));
  $('file').addEventListener('change', () => run(onUpload));
  $('synth-add').addEventListener('click', () => run(onSynth));
  $('extract').addEventListener('click', () => run(onExtract));
  $('loop').addEventListener('click', () => run(onLoop));
  $('connect').addEventListener('click', () => run(onConnect));
  $('train').addEventListener('click', () => run(onTrain));
  for (const id of ['emph-input', 'emph-mode', 'emph-cycles']) $(id).addEventListener('change', scheduleEmphasize);
  $('play').addEventListener('click', () => {
    state.playing = !state.playing;
    $('play').textContent = state.playing ? 'Pause' : 'Play';
  });
  $('frame').addEventListener('input', () => {
    state.playing = false;
    $('play').textContent = 'Play';
    state.frame = Number($('frame').value);
  });
  $('download').addEventListener('click', download);
  $('download-glb').addEventListener('click', () => run(downloadGlb));
  renderClips();
  discoverEndpoints();
  initScene({ api, run, showReport, endpointAvailable, ApiProblem, clipFrom, state, colours: COLOURS, sideOf });
  requestAnimationFrame(tick);
  document.body.dataset.ready = 'true';
}

init();
