// BVH parsing and forward kinematics for the preview page. Plain ES module,
// no dependencies, so node's test runner can check it too (web/e2e/bvh.test.mjs).
//
// Conventions follow the file: angles in degrees, lengths in the file's unit,
// frameTime in seconds. A joint's local rotation is the product of its axis
// rotations in its own channel order; a joint with position channels takes
// them as its local translation instead of OFFSET (real files, e.g. the
// Bandai Namco clips, put 6 channels on every joint).

/** Parse BVH text into {joints, frames, frameTime, channelCount, values}. Throws Error with a line number. */
export function parseBvh(text) {
  const lines = text.split(/\r\n|\n|\r/);
  let li = 0;
  let tokens = [];
  let ti = 0;
  const next = () => {
    while (ti >= tokens.length) {
      if (li >= lines.length) throw new Error('unexpected end of file in HIERARCHY');
      tokens = lines[li].trim().split(/\s+/).filter((t) => t.length > 0);
      ti = 0;
      li += 1;
    }
    return tokens[ti++];
  };
  const fail = (msg) => {
    throw new Error(`line ${li}: ${msg}`);
  };
  const num = () => {
    const t = next();
    const v = Number(t);
    if (!Number.isFinite(v)) fail(`expected a number, found "${t}"`);
    return v;
  };
  const expect = (word) => {
    const t = next();
    if (t !== word) fail(`expected "${word}", found "${t}"`);
  };

  expect('HIERARCHY');
  const joints = [];
  let channelCount = 0;
  const stack = [];
  let kw = next();
  if (kw !== 'ROOT') fail(`expected "ROOT", found "${kw}"`);
  for (;;) {
    if (kw === 'ROOT' || kw === 'JOINT') {
      const name = next();
      expect('{');
      const parent = stack.length ? stack[stack.length - 1] : -1;
      const joint = { name, parent, offset: [0, 0, 0], channels: [], channelStart: channelCount, endSite: null };
      joints.push(joint);
      stack.push(joints.length - 1);
    } else if (kw === 'OFFSET') {
      const j = joints[stack[stack.length - 1]];
      j.offset = [num(), num(), num()];
    } else if (kw === 'CHANNELS') {
      const j = joints[stack[stack.length - 1]];
      const n = num();
      if (!Number.isInteger(n) || n < 0 || n > 6) fail(`bad channel count ${n}`);
      j.channelStart = channelCount;
      for (let k = 0; k < n; k++) {
        const c = next();
        const m = /^([XYZ])(position|rotation)$/.exec(c);
        if (!m) fail(`unknown channel "${c}"`);
        j.channels.push({ axis: 'XYZ'.indexOf(m[1]), kind: m[2] === 'position' ? 'pos' : 'rot' });
      }
      channelCount += n;
    } else if (kw === 'End') {
      expect('Site');
      expect('{');
      expect('OFFSET');
      const off = [num(), num(), num()];
      expect('}');
      if (!stack.length) fail('End Site outside a joint');
      joints[stack[stack.length - 1]].endSite = off;
    } else if (kw === '}') {
      if (!stack.length) fail('unbalanced "}"');
      stack.pop();
    } else if (kw === 'MOTION') {
      if (stack.length) fail('MOTION inside an open joint');
      break;
    } else {
      fail(`unknown keyword "${kw}"`);
    }
    kw = next();
    if (kw === 'ROOT' && stack.length === 0) fail('several roots are not supported');
  }
  // Motion header: "Frames: N" and "Frame Time: t", each on its own line.
  const header = (re, what) => {
    while (li < lines.length && lines[li].trim() === '') li++;
    const m = re.exec(lines[li] || '');
    li++;
    if (!m) fail(`expected ${what}`);
    return Number(m[1]);
  };
  const frames = header(/^\s*Frames:\s*(\S+)\s*$/, '"Frames: N"');
  const frameTime = header(/^\s*Frame Time:\s*(\S+)\s*$/, '"Frame Time: t"');
  if (!Number.isInteger(frames) || frames < 0) fail('bad frame count');
  if (!(frameTime > 0)) fail('frame time must be positive');
  const values = new Float64Array(frames * channelCount);
  let f = 0;
  for (; li < lines.length && f < frames; li++) {
    const line = lines[li].trim();
    if (line === '') continue;
    const parts = line.split(/\s+/);
    if (parts.length !== channelCount) throw new Error(`line ${li + 1}: ${parts.length} values, expected ${channelCount}`);
    for (let c = 0; c < channelCount; c++) {
      const v = Number(parts[c]);
      if (!Number.isFinite(v)) throw new Error(`line ${li + 1}: bad number "${parts[c]}"`);
      values[f * channelCount + c] = v;
    }
    f++;
  }
  if (f !== frames) throw new Error(`Frames: ${frames} but ${f} frame lines`);
  return { joints, frames, frameTime, channelCount, values };
}

// 3x3 matrices are row-major arrays of 9 numbers.
function mul3(a, b) {
  const r = new Array(9);
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      r[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
    }
  }
  return r;
}

function axisRotation(axis, deg) {
  const t = (deg * Math.PI) / 180;
  const c = Math.cos(t);
  const s = Math.sin(t);
  if (axis === 0) return [1, 0, 0, 0, c, -s, 0, s, c];
  if (axis === 1) return [c, 0, s, 0, 1, 0, -s, 0, c];
  return [c, -s, 0, s, c, 0, 0, 0, 1];
}

function apply3(m, v) {
  return [
    m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
    m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
    m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
  ];
}

/**
 * World positions of every joint at one frame: {joints: [[x,y,z]...], ends: [[x,y,z] | null ...]}.
 * Joints come in file order, so a parent is always computed before its children.
 */
export function forwardKinematics(clip, frame) {
  const { joints, channelCount, values } = clip;
  const base = frame * channelCount;
  const rot = new Array(joints.length);
  const pos = new Array(joints.length);
  const ends = new Array(joints.length).fill(null);
  for (let j = 0; j < joints.length; j++) {
    const joint = joints[j];
    const local = joint.offset.slice();
    let hasPos = false;
    let r = [1, 0, 0, 0, 1, 0, 0, 0, 1];
    for (let k = 0; k < joint.channels.length; k++) {
      const ch = joint.channels[k];
      const v = values[base + joint.channelStart + k];
      if (ch.kind === 'pos') {
        if (!hasPos) {
          // Position channels replace OFFSET; an axis without a channel stays 0.
          local[0] = 0;
          local[1] = 0;
          local[2] = 0;
          hasPos = true;
        }
        local[ch.axis] = v;
      } else {
        r = mul3(r, axisRotation(ch.axis, v));
      }
    }
    if (joint.parent < 0) {
      rot[j] = r;
      pos[j] = local;
    } else {
      const pr = rot[joint.parent];
      const pp = pos[joint.parent];
      const d = apply3(pr, local);
      pos[j] = [pp[0] + d[0], pp[1] + d[1], pp[2] + d[2]];
      rot[j] = mul3(pr, r);
    }
    if (joint.endSite) {
      const d = apply3(rot[j], joint.endSite);
      ends[j] = [pos[j][0] + d[0], pos[j][1] + d[1], pos[j][2] + d[2]];
    }
  }
  return { joints: pos, ends };
}

/**
 * Which joint pairs are drawn as bones. A joint whose position channels move
 * over the clip is carried by root motion, not by a bone: real files (the
 * Bandai Namco clips) hang the walking Hips under a joint_Root that stays at
 * the origin, and a "bone" from there would sweep across the floor.
 * Returns {bones: [[parent, child]], body: [bool per joint]}; body joints are
 * those touched by a drawn bone or carrying an End Site.
 */
export function skeletonBones(clip) {
  const { joints, frames, channelCount, values } = clip;
  const animated = joints.map((j) =>
    j.channels.some((ch, k) => {
      if (ch.kind !== 'pos') return false;
      const c = j.channelStart + k;
      let lo = Infinity;
      let hi = -Infinity;
      for (let f = 0; f < frames; f++) {
        const v = values[f * channelCount + c];
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
      return frames > 0 && hi - lo > 1e-6 * (1 + Math.abs(hi));
    }),
  );
  const bones = [];
  const body = joints.map((j) => j.endSite !== null);
  joints.forEach((j, i) => {
    if (j.parent >= 0 && !animated[i]) {
      bones.push([j.parent, i]);
      body[j.parent] = true;
      body[i] = true;
    }
  });
  // A skeleton of one joint (or only moving joints) still shows its joints.
  if (!body.some((b) => b)) body.fill(true);
  return { bones, body };
}

/**
 * Framing for a clip: walking direction (radians about +Y, from the body's
 * net horizontal travel), ground height and body height (file units), from
 * a sample of frames; plus the bones to draw.
 */
export function clipFraming(clip) {
  const { bones, body } = skeletonBones(clip);
  const n = clip.frames;
  if (n === 0) return { heading: 0, ground: 0, height: 1, bones, body };
  const step = Math.max(1, Math.floor(n / 120));
  let minY = Infinity;
  let maxHeight = 0;
  for (let f = 0; f < n; f += step) {
    const p = forwardKinematics(clip, f);
    let lo = Infinity;
    let hi = -Infinity;
    const pts = p.joints.filter((_, i) => body[i]).concat(p.ends.filter((e) => e));
    for (const q of pts) {
      lo = Math.min(lo, q[1]);
      hi = Math.max(hi, q[1]);
    }
    minY = Math.min(minY, lo);
    maxHeight = Math.max(maxHeight, hi - lo);
  }
  const a = bodyCentre(forwardKinematics(clip, 0), body);
  const b = bodyCentre(forwardKinematics(clip, n - 1), body);
  const dx = b[0] - a[0];
  const dz = b[2] - a[2];
  const travel = Math.hypot(dx, dz);
  const heading = travel > 0.05 * maxHeight ? Math.atan2(dx, dz) : 0;
  return { heading, ground: minY, height: maxHeight > 0 ? maxHeight : 1, bones, body };
}

/** Centre of the body: the mean position of the body joints (all joints when `body` is omitted). */
export function bodyCentre(pose, body) {
  const c = [0, 0, 0];
  let k = 0;
  pose.joints.forEach((q, i) => {
    if (body && !body[i]) return;
    c[0] += q[0];
    c[1] += q[1];
    c[2] += q[2];
    k += 1;
  });
  k = k || 1;
  return [c[0] / k, c[1] / k, c[2] / k];
}

// The toe point of an ankle joint as the server finds it: the ankle's child
// (its End Site when it has one), else the ankle's own End Site.
export function toePoint(clip, ankle) {
  const kids = clip.joints.map((j, i) => (j.parent === ankle ? i : -1)).filter((i) => i >= 0);
  const toe = kids.find((i) => /toe/i.test(clip.joints[i].name)) ?? kids[0];
  if (toe === undefined) return (pose) => pose.ends[ankle];
  return (pose) => pose.ends[toe] || pose.joints[toe];
}

/** A readable name for a labels object: "gender=female, age=old". */
export function formatLabels(labels) {
  return Object.entries(labels || {})
    .map(([k, v]) => `${k}=${v}`)
    .join(', ');
}

/** Parse "gender=female, age=old" (or "gender: female") into an object; throws on a malformed entry. */
export function parseLabels(text) {
  const out = {};
  for (const part of text.split(/[,;\n]/)) {
    const p = part.trim();
    if (!p) continue;
    const m = /^([^=:]+)[=:](.+)$/.exec(p);
    if (!m) throw new Error(`label "${p}" is not attribute=value`);
    out[m[1].trim()] = m[2].trim();
  }
  return out;
}
