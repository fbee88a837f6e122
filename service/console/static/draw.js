// The console's canvases: a person's skeleton (front and top views), the recent probability
// of each behaviour, and the field map. Pure drawing: each function takes a canvas and the
// data, and knows nothing of the event stream. Labels live in HTML beside the canvases
// wherever they could collide with what is drawn.

// Canonical frame (recogniser/joints.py): metres, x to the camera's right, y up, z towards
// the camera. The field frame (service/frames.py): metres north, east, down from the origin.

export const BONES = [
  ["head", "neck"], ["neck", "torso"],
  ["neck", "shoulder_left"], ["shoulder_left", "elbow_left"],
  ["elbow_left", "wrist_left"], ["wrist_left", "hand_left"],
  ["neck", "shoulder_right"], ["shoulder_right", "elbow_right"],
  ["elbow_right", "wrist_right"], ["wrist_right", "hand_right"],
];

const ARM_OF = {
  hand_left: ["shoulder_left", "elbow_left", "wrist_left", "hand_left"],
  hand_right: ["shoulder_right", "elbow_right", "wrist_right", "hand_right"],
};

const COLOURS = {
  take_off: "#1f77b4", land: "#8c564b", hover: "#2ca02c",
  summon: "#9467bd", circle: "#e8740c", no_gesture: "#8a8a8a",
};
const SPARE = ["#d62728", "#17becf", "#bcbd22", "#e377c2"];

export const ISOLATED = "#e8740c";
export const BODY = "#2b3a4a";

/** A colour per behaviour, fixed for the known ones. */
export function colourOf(behaviour, index = 0) {
  return COLOURS[behaviour] ?? SPARE[index % SPARE.length];
}

/** Size the canvas's backing store to its CSS box (times the pixel ratio); a context in
 * CSS pixels, cleared, and the box's width and height. */
function prepare(canvas) {
  const ratio = window.devicePixelRatio || 1;
  const width = canvas.clientWidth || canvas.width;
  const height = canvas.clientHeight || canvas.height;
  if (canvas.width !== Math.round(width * ratio) || canvas.height !== Math.round(height * ratio)) {
    canvas.width = Math.round(width * ratio);
    canvas.height = Math.round(height * ratio);
  }
  const ctx = canvas.getContext("2d");
  ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
  ctx.clearRect(0, 0, width, height);
  return { ctx, width, height };
}

function note(ctx, text, x, y, align = "center") {
  ctx.fillStyle = "#6b7785";
  ctx.font = "12px system-ui, sans-serif";
  ctx.textAlign = align;
  ctx.textBaseline = "middle";
  ctx.fillText(text, x, y);
}

/**
 * One view of a skeleton.
 * @param {HTMLCanvasElement} canvas
 * @param {Object<string, number[]|null>} joints  canonical positions, null where untracked
 * @param {"front"|"top"} view  front: x right, y up (as the camera sees the person);
 *   top: x right, z down the canvas (from above, the camera at the bottom)
 * @param {string|null} isolated  the joint the recogniser isolated (e.g. "hand_right")
 * @param {number[][]} trail  recent positions of the isolated (or right) hand
 */
export function drawSkeleton(canvas, joints, view, isolated, trail) {
  const { ctx, width, height } = prepare(canvas);
  ctx.strokeStyle = "#e3e7ec";
  ctx.lineWidth = 1;
  ctx.strokeRect(0.5, 0.5, width - 1, height - 1);
  const tracked = Object.entries(joints || {}).filter(([, p]) => p);
  if (!tracked.length) {
    note(ctx, "no joints tracked", width / 2, height / 2);
    return;
  }
  // Centre on the torso (or what is tracked); 1.7 m across the smaller side: a raised
  // hand (0.9 m above the torso) and one at full reach (0.6 m aside or forward) stay in.
  const centre = joints.torso || tracked.map(([, p]) => p).reduce(
    (a, p) => a.map((c, i) => c + p[i] / tracked.length), [0, 0, 0]);
  const scale = Math.min(width, height) / 1.7;
  // The middle of the view: above the torso in front (the body is mostly above it), in
  // front of it from above (hands reach towards the camera, rarely behind the back).
  const at = (p) => view === "front"
    ? [width / 2 + (p[0] - centre[0]) * scale, height / 2 - (p[1] - centre[1] - 0.22) * scale]
    : [width / 2 + (p[0] - centre[0]) * scale, height / 2 + (p[2] - centre[2] - 0.15) * scale];
  const arm = new Set(ARM_OF[isolated] || []);

  if (trail && trail.length > 1) {
    ctx.strokeStyle = isolated ? "rgba(232, 116, 12, 0.45)" : "rgba(43, 58, 74, 0.25)";
    ctx.lineWidth = 2;
    ctx.setLineDash([3, 3]);
    ctx.beginPath();
    trail.forEach((p, i) => { const [x, y] = at(p); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke();
    ctx.setLineDash([]);
  }
  for (const [a, b] of BONES) {
    if (!joints[a] || !joints[b]) continue;
    const hot = arm.has(a) && arm.has(b);
    ctx.strokeStyle = hot ? ISOLATED : BODY;
    ctx.lineWidth = hot ? 5 : 3;
    ctx.lineCap = "round";
    ctx.beginPath();
    ctx.moveTo(...at(joints[a]));
    ctx.lineTo(...at(joints[b]));
    ctx.stroke();
  }
  for (const [name, p] of tracked) {
    const [x, y] = at(p);
    const hot = name === isolated;
    const radius = name === "head" ? 11 : hot ? 7 : 3.5;
    ctx.beginPath();
    ctx.arc(x, y, radius, 0, 2 * Math.PI);
    if (name === "head") {
      ctx.strokeStyle = BODY;
      ctx.lineWidth = 3;
      ctx.stroke();
    } else {
      ctx.fillStyle = hot ? ISOLATED : BODY;
      ctx.fill();
    }
  }
  // The subject's own right and left, which the camera sees mirrored.
  for (const [name, letter] of [["hand_right", "R"], ["hand_left", "L"]]) {
    if (!joints[name]) continue;
    const [x, y] = at(joints[name]);
    ctx.fillStyle = name === isolated ? ISOLATED : "#44505c";
    ctx.font = "bold 12px system-ui, sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(letter, x + (joints[name][0] < centre[0] ? -14 : 14), y);
  }
  if (view === "top") note(ctx, "camera", width / 2, height - 10);
}

/**
 * The probability of each behaviour and no-gesture over the last `span` seconds.
 * @param {HTMLCanvasElement} canvas
 * @param {{t: number, p: Object<string, number>}[]} history  t in seconds (page clock)
 * @param {string[]} names  behaviours then no_gesture, in legend order
 * @param {number} now  the page clock (s)
 * @param {number} gate  the safety gate's min_confidence, drawn dashed
 */
export function drawProbabilities(canvas, history, names, now, gate, span = 10) {
  const { ctx, width, height } = prepare(canvas);
  const left = 34, right = 8, top = 8, bottom = 20;
  const w = width - left - right, h = height - top - bottom;
  const x = (t) => left + (1 - (now - t) / span) * w;
  const y = (p) => top + (1 - p) * h;
  ctx.font = "11px system-ui, sans-serif";
  ctx.textBaseline = "middle";
  ctx.textAlign = "right";
  for (const [p, label] of [[0, "0"], [0.5, "0.5"], [1, "1"]]) {
    ctx.strokeStyle = "#e3e7ec";
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(left, y(p));
    ctx.lineTo(left + w, y(p));
    ctx.stroke();
    ctx.fillStyle = "#6b7785";
    ctx.fillText(label, left - 6, y(p));
  }
  if (gate > 0 && gate < 1) {
    ctx.strokeStyle = "#c0392b";
    ctx.setLineDash([4, 4]);
    ctx.beginPath();
    ctx.moveTo(left, y(gate));
    ctx.lineTo(left + w, y(gate));
    ctx.stroke();
    ctx.setLineDash([]);
  }
  ctx.textAlign = "center";
  ctx.textBaseline = "alphabetic";
  ctx.fillStyle = "#6b7785";
  for (const ago of [span, span / 2, 0]) {
    ctx.fillText(ago ? `-${ago} s` : "now", Math.min(x(now - ago), left + w - 12), height - 5);
  }
  const recent = history.filter((s) => now - s.t <= span);
  if (recent.length < 2) return;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top - 2, w, h + 4);
  ctx.clip();
  names.forEach((name, index) => {
    ctx.strokeStyle = colourOf(name, index);
    ctx.lineWidth = name === "no_gesture" ? 1.5 : 2;
    ctx.beginPath();
    recent.forEach((s, i) => {
      const px = x(s.t), py = y(s.p[name] ?? 0);
      i ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
    });
    ctx.stroke();
  });
  ctx.restore();
}

/**
 * The field seen from above: north up, east right, metres from the field origin.
 * @param {HTMLCanvasElement} canvas
 * @param {Object} map  {radius, drone: [n,e,d]|null, path: [n,e][], users: {name: [n,e,d]},
 *   configuredUser: [n,e,d], target: [n,e,d]|null}
 */
export function drawMap(canvas, map) {
  const { ctx, width, height } = prepare(canvas);
  const size = Math.min(width, height);
  const extent = map.radius * 1.12; // metres from the centre to the edge
  const scale = size / (2 * extent);
  const cx = width / 2, cy = height / 2;
  const at = (n, e) => [cx + e * scale, cy - n * scale];

  ctx.fillStyle = "#f7f9fb";
  ctx.fillRect(0, 0, width, height);
  // A grid every 5 m, labelled along the bottom and left edges.
  ctx.strokeStyle = "#e3e7ec";
  ctx.lineWidth = 1;
  ctx.font = "10px system-ui, sans-serif";
  ctx.fillStyle = "#8a95a1";
  const step = map.radius > 40 ? 10 : 5;
  for (let m = -Math.floor(extent / step) * step; m <= extent; m += step) {
    const [gx] = at(0, m), [, gy] = at(m, 0);
    ctx.beginPath(); ctx.moveTo(gx, 0); ctx.lineTo(gx, height); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(0, gy); ctx.lineTo(width, gy); ctx.stroke();
    if (m !== 0 && Math.abs(m) < extent - step / 3) {
      ctx.textAlign = "center"; ctx.textBaseline = "bottom";
      ctx.fillText(`${m}`, gx, height - 2);
      ctx.textAlign = "left"; ctx.textBaseline = "middle";
      ctx.fillText(`${m}`, 3, gy);
    }
  }
  // The geofence.
  ctx.strokeStyle = "#c0392b";
  ctx.lineWidth = 2;
  ctx.setLineDash([6, 4]);
  ctx.beginPath();
  ctx.arc(cx, cy, map.radius * scale, 0, 2 * Math.PI);
  ctx.stroke();
  ctx.setLineDash([]);
  // The field origin.
  ctx.strokeStyle = "#44505c";
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.moveTo(cx - 6, cy); ctx.lineTo(cx + 6, cy); ctx.moveTo(cx, cy - 6); ctx.lineTo(cx, cy + 6);
  ctx.stroke();
  // North.
  ctx.fillStyle = "#44505c";
  ctx.font = "bold 12px system-ui, sans-serif";
  ctx.textAlign = "right"; ctx.textBaseline = "top";
  ctx.fillText("N ↑", width - 6, 6);

  if (map.path.length > 1) {
    ctx.strokeStyle = "#1f77b4";
    ctx.lineWidth = 2;
    ctx.beginPath();
    map.path.forEach(([n, e], i) => { const [x, y] = at(n, e); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke();
  }
  if (map.target) {
    const [x, y] = at(map.target[0], map.target[1]);
    ctx.strokeStyle = "#9467bd"; ctx.lineWidth = 2.5;
    ctx.beginPath();
    ctx.moveTo(x - 6, y - 6); ctx.lineTo(x + 6, y + 6); ctx.moveTo(x + 6, y - 6); ctx.lineTo(x - 6, y + 6);
    ctx.stroke();
  }
  // The drone is a ring, so that a user standing under it (at take-off) stays visible.
  if (map.drone) {
    const [x, y] = at(map.drone[0], map.drone[1]);
    ctx.strokeStyle = map.inAir ? "#1f77b4" : "#7f8c9a";
    ctx.lineWidth = 4;
    ctx.beginPath();
    ctx.arc(x, y, 10, 0, 2 * Math.PI);
    ctx.stroke();
  }
  const people = Object.values(map.users);
  if (!people.length && map.configuredUser) people.push(map.configuredUser);
  for (const p of people) star(ctx, ...at(p[0], p[1]), 7, "#111");
}

function star(ctx, x, y, r, colour) {
  ctx.fillStyle = colour;
  ctx.beginPath();
  for (let i = 0; i < 10; i++) {
    const radius = i % 2 ? r * 0.45 : r;
    const angle = -Math.PI / 2 + (i * Math.PI) / 5;
    const px = x + radius * Math.cos(angle), py = y + radius * Math.sin(angle);
    i ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
  }
  ctx.closePath();
  ctx.fill();
}
