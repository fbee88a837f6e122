// The console's state and its one source: the service's live event stream (GET /events,
// server-sent events, read with the token typed into the page). Every event updates the
// state and the text it touches at once; the canvases are redrawn on the next animation
// frame. A broken stream is reopened by itself (a restarted service sends a fresh "hello",
// which resets everything).

import { colourOf, drawMap, drawProbabilities, drawSkeleton } from "./draw.js";
import { CommandLog } from "./commands.js";
import { readHeaders, setupControl } from "./control.js";

const TYPES = ["hello", "decision", "intent", "refusal", "command", "status", "skeleton", "view"];
const PLOT_SPAN_S = 10;
const TRAIL_S = 1.5; // the recogniser's window: the hand path it classifies
const SILENCE_S = 5; // no event for this long (status comes 10 times a second): reconnect
const PATH_POINTS = 5000;
const NEWS_S = 15; // the autopilot's last status text is shown this long after it came

const $ = (id) => document.getElementById(id);
const clock = () => performance.now() / 1000;
const log = new CommandLog($("commands").tBodies[0], (name) => label(name));

const state = {
  hello: null,
  status: null,
  users: new Map(), // name -> the user's card and what it shows
  path: [], // the drone's [north, east], newest last
  dirty: true,
};

// What the page received, by type: read by people (the footer) and by the benchmark.
// lags: seconds from the service stamping a status event to the page handling it.
// viewsShown: annotated camera frames loaded and shown.
const stats = {
  totals: Object.fromEntries(TYPES.map((t) => [t, 0])), rates: {}, hellos: 0, lags: [], viewsShown: 0,
};
window.pantomimeConsole = stats;

// -- the stream -------------------------------------------------------------------------------
// Read with fetch, not EventSource: reads need the read or the operator token whenever the
// service has one, and EventSource cannot send an Authorization header (a token in the URL
// would end up in logs and history). The stream is parsed here: "event:" and "data:" lines,
// an empty line ends an event, ":" lines are keep-alives.

let stream = null; // the AbortController of the open stream
let lastEvent = 0;
let retry = null;

async function connect() {
  if (stream) stream.abort();
  clearTimeout(retry);
  const mine = new AbortController();
  stream = mine;
  setLink("connecting", "connecting…");
  lastEvent = clock();
  let reply;
  try {
    reply = await fetch(new URL("../events", location.href), {
      headers: readHeaders(), signal: mine.signal, cache: "no-store",
    });
  } catch {
    if (stream === mine) reconnect("reconnecting", "reconnecting…");
    return;
  }
  if (reply.status === 401) {
    reconnect("locked", "locked: type the read or operator token");
    return;
  }
  if (!reply.ok) {
    reconnect("reconnecting", `refused (HTTP ${reply.status}), retrying…`);
    return;
  }
  setLink("live", "live");
  const reader = reply.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buffer += value;
      let end;
      while ((end = buffer.indexOf("\n\n")) >= 0) {
        dispatch(buffer.slice(0, end));
        buffer = buffer.slice(end + 2);
      }
    }
  } catch { /* aborted, or the stream broke */ }
  if (stream === mine) reconnect("reconnecting", "reconnecting…");
}

function reconnect(kind, text) {
  setLink(kind, text);
  clearTimeout(retry);
  retry = setTimeout(connect, 1000);
}

function dispatch(block) {
  let type = "message";
  const data = [];
  for (const line of block.split("\n")) {
    if (line.startsWith("event: ")) type = line.slice(7);
    else if (line.startsWith("data: ")) data.push(line.slice(6));
  }
  lastEvent = clock();
  if (!data.length || !TYPES.includes(type)) return;
  stats.totals[type] += 1;
  handlers[type](JSON.parse(data.join("\n")));
}

setInterval(() => {
  if (clock() - lastEvent > SILENCE_S) connect(); // a stalled stream that never closed
}, 1000);
window.addEventListener("pantomime-token", () => connect()); // a new token: read with it

function setLink(kind, text) {
  const link = $("link");
  link.dataset.state = kind;
  link.textContent = text;
}

// -- events -----------------------------------------------------------------------------------

const handlers = {
  hello(event) {
    stats.hellos += 1;
    state.hello = event;
    for (const user of state.users.values()) user.card.remove();
    state.users.clear();
    state.path = [];
    log.reset();
    for (const [name, decision] of Object.entries(event.decisions)) handlers.decision(decision, name);
    for (const intent of event.intents) log.addIntent(intent);
    for (const record of event.commands) log.addRecord(record);
    for (const [name, sequence] of Object.entries(event.views)) handlers.view({ user: name, sequence });
    $("fence-key").textContent = `geofence ${event.settings.geofence_radius_m} m`;
    handlers.status(event.status);
    renderLog();
  },

  decision(event) {
    const user = userOf(event.user);
    const now = clock();
    user.decision = event;
    user.history.push({ t: now, p: event.probabilities });
    while (user.history.length && now - user.history[0].t > PLOT_SPAN_S + 1) user.history.shift();
    if (event.changed && event.behaviour !== state.hello?.no_gesture) {
      user.lastRecognised = { behaviour: event.behaviour, at: now };
      user.refused = null;
    }
    if (event.user_ned) user.position = event.user_ned;
    const card = user.card;
    const behaviour = card.querySelector(".behaviour");
    behaviour.textContent = label(event.behaviour);
    behaviour.dataset.behaviour = event.behaviour;
    behaviour.title = `confidence ${event.confidence.toFixed(2)}`;
    const candidate = event.probabilities[event.candidate] ?? 0;
    card.querySelector(".candidate").textContent =
      `${label(event.candidate)} (${candidate.toFixed(2)})`;
    card.querySelector(".reason").textContent = event.reason || "classified";
    const hand = card.querySelector(".hand");
    hand.textContent = event.joint ? `isolated: ${handName(event.joint)}` : "no hand isolated";
    hand.classList.toggle("isolated", Boolean(event.joint));
    showTracking(user);
    showLastRecognised(user);
    state.dirty = true;
  },

  refusal(event) {
    const user = userOf(event.user);
    const gate = user.card.querySelector(".gate");
    // The rest of a refused run is "duplicate": keep saying why it was refused.
    if (event.refusal === "duplicate" && user.refused?.behaviour === event.behaviour) return;
    const what = event.behaviour === state.hello?.no_gesture ? "" : ` (${label(event.behaviour)})`;
    gate.textContent = `refused: ${event.why || event.refusal}${what}`;
    gate.dataset.kind = "refused";
    if (event.final) { // recognised, but the drone cannot do it now: say so where it shows
      user.refused = { behaviour: event.behaviour, why: event.why || event.refusal };
      showLastRecognised(user);
      log.addRefusal(event);
      renderLog();
    }
  },

  intent(event) {
    log.addIntent(event);
    if (state.users.has(event.source)) {
      const gate = state.users.get(event.source).card.querySelector(".gate");
      gate.textContent = `passed: ${label(event.action)} sent to the drone`;
      gate.dataset.kind = "passed";
    }
    renderLog();
  },

  command(event) {
    log.addRecord(event);
    renderLog();
  },

  status(event) {
    const before = JSON.stringify([state.status?.running, state.status?.orbiting]);
    state.status = event;
    if (JSON.stringify([event.running, event.orbiting]) !== before) renderLog();
    stats.lags.push(Date.now() / 1000 - event.time);
    if (stats.lags.length > 600) stats.lags.shift();
    const drone = event.drone;
    if (drone?.field_ned) {
      const [n, e] = drone.field_ned;
      const last = state.path[state.path.length - 1];
      if (!last || Math.hypot(n - last[0], e - last[1]) > 0.05) state.path.push([n, e]);
      if (state.path.length > PATH_POINTS) state.path.shift();
    }
    showDrone(event);
    showControl(event.control, event.refusals);
    for (const user of state.users.values()) showTracking(user);
    state.dirty = true;
  },

  skeleton(event) {
    const user = userOf(event.user);
    user.joints = event.joints;
    user.skeletonAt = clock();
    const hand = event.joints[user.decision?.joint || "hand_right"];
    if (hand) user.trail.push({ t: user.skeletonAt, p: hand });
    while (user.trail.length && user.skeletonAt - user.trail[0].t > TRAIL_S) user.trail.shift();
    if (event.user_ned) user.position = event.user_ned;
    showTracking(user);
    state.dirty = true;
  },

  view(event) {
    const user = userOf(event.user);
    user.viewWanted = event.sequence;
    if (!user.viewLoading) loadView(user); // else: the newest is asked for once this is in
  },
};

/** Load the user's newest annotated frame into a new image and swap it in once it has
 * loaded (no flicker), one request at a time (a slow link skips frames, never queues them).
 * Fetched with the read token, shown from a blob URL (released when the next replaces it). */
async function loadView(user) {
  const figure = user.card.querySelector(".camera");
  const sequence = user.viewWanted;
  user.viewLoading = true;
  let blob = null;
  try {
    const url = new URL(`../view/${encodeURIComponent(user.name)}?n=${sequence}`, location.href);
    const reply = await fetch(url, { headers: readHeaders(), cache: "no-store" });
    if (reply.ok) blob = await reply.blob();
  } catch { /* the next notice asks again */ }
  if (!blob) {
    user.viewLoading = false;
    return;
  }
  const next = new Image();
  next.className = "frame";
  next.alt = "the tracker's annotated camera frame";
  next.onload = () => {
    const old = figure.querySelector("img");
    if (old.src.startsWith("blob:")) URL.revokeObjectURL(old.src);
    old.replaceWith(next);
    figure.hidden = false;
    stats.viewsShown += 1;
    user.viewLoading = false;
    if (user.viewWanted !== sequence) loadView(user);
  };
  next.onerror = () => {
    URL.revokeObjectURL(next.src);
    user.viewLoading = false;
  };
  next.src = URL.createObjectURL(blob);
}

// -- people -----------------------------------------------------------------------------------

function userOf(name) {
  let user = state.users.get(name);
  if (user) return user;
  const card = $("user-card").content.firstElementChild.cloneNode(true);
  card.dataset.user = name;
  card.querySelector(".name").textContent = name;
  const names = [...(state.hello?.behaviours ?? []), state.hello?.no_gesture ?? "no_gesture"];
  card.querySelector(".plot-legend").replaceChildren(...names.map((behaviour, index) => {
    const item = document.createElement("li");
    const swatch = document.createElement("span");
    swatch.className = "swatch";
    swatch.style.background = colourOf(behaviour, index);
    item.append(swatch, label(behaviour));
    return item;
  }));
  user = { name, card, names, history: [], trail: [], joints: null, decision: null,
    lastRecognised: null, refused: null, position: null, skeletonAt: 0 };
  state.users.set(name, user);
  const list = $("users");
  const after = [...list.children].find((c) => c.dataset.user > name);
  list.insertBefore(card, after ?? null);
  $("no-users").hidden = true;
  addUserChoice(name);
  return user;
}

function addUserChoice(name) {
  const select = $("user-select");
  if ([...select.options].some((o) => o.value === name)) return;
  if (select.options.length === 1 && select.options[0].value === "") select.options[0].remove();
  select.add(new Option(name, name));
}

function showTracking(user) {
  const pill = user.card.querySelector(".tracking");
  // The service forgets a stream 10 s after its last frame: from then on the page counts.
  const age = state.status?.streams?.[user.name]
    ?? (user.skeletonAt ? clock() - user.skeletonAt : undefined);
  const stall = state.hello?.settings.stall_s ?? 1;
  const joints = Object.values(user.joints ?? {});
  const seen = joints.filter(Boolean).length;
  let kind = "ok", text = `tracked (${seen}/${joints.length} joints)`;
  if (age !== undefined && age > stall) {
    kind = "bad"; text = `stalled: no frame for ${age.toFixed(1)} s`;
  } else if (user.decision?.reason === "tracking lost" || (user.joints && seen === 0)) {
    kind = "bad"; text = "tracking lost";
  } else if (!user.joints) {
    kind = "warn"; text = "no skeleton yet";
  } else if (seen < joints.length) {
    kind = "warn"; text = `partly tracked (${seen}/${joints.length} joints)`;
  }
  pill.dataset.state = kind;
  pill.textContent = text;
  user.card.querySelector(".controller").hidden = state.status?.control.controller !== user.name;
}

function showLastRecognised(user) {
  const last = user.lastRecognised;
  const element = user.card.querySelector(".last");
  let text = last ? `${label(last.behaviour)}, ${(clock() - last.at).toFixed(0)} s ago` : "nothing yet";
  const refused = last && user.refused?.behaviour === last.behaviour;
  if (refused) text += ` — refused: ${user.refused.why}`;
  element.textContent = text;
  element.dataset.kind = refused ? "refused" : "";
}

// -- the drone and control ----------------------------------------------------------------------

function tile(id, text, kind = "") {
  const element = $(id);
  element.textContent = text;
  element.dataset.state = kind;
}

function showDrone(event) {
  const d = event.drone;
  if (!d) {
    tile("d-link", state.hello?.drone_configured === false ? "none configured" : "–", "warn");
    for (const id of ["d-mode", "d-armed", "d-air", "d-height", "d-battery", "d-speed", "d-position", "d-health"]) tile(id, "–");
    $("d-activity").textContent = "no vehicle: the service recognises, flies nothing";
    return;
  }
  tile("d-link", d.connected ? "connected" : "lost", d.connected ? "ok" : "bad");
  const orbit = event.orbiting;
  // PX4's Orbit has no MAVSDK flight mode of its own: MAVSDK reports it as POSCTL.
  tile("d-mode", orbit ? "ORBIT" : d.flight_mode, orbit ? "warn" : "");
  $("d-mode").title = orbit ? "PX4 Orbit (MAVSDK reports POSCTL)" : "";
  tile("d-armed", d.armed ? "armed" : "disarmed", d.armed ? "warn" : "");
  tile("d-air", d.in_air ? "flying" : "on the ground", d.in_air ? "warn" : "");
  const height = d.relative_altitude_m;
  tile("d-height", height === null ? "–" : `${height.toFixed(1)} m`);
  const battery = d.battery_percent;
  tile("d-battery", battery === null ? "–" : `${battery.toFixed(0)} %`, battery !== null && battery < 25 ? "bad" : "");
  const v = d.velocity_ned;
  tile("d-speed", v ? `${Math.hypot(v[0], v[1], v[2]).toFixed(1)} m/s` : "–");
  tile("d-position", d.field_ned ? `${d.field_ned[0].toFixed(1)}, ${d.field_ned[1].toFixed(1)} m` : "–");
  tile("d-health", d.health_ok ? "yes" : "no", d.health_ok ? "ok" : "warn");
  const running = event.running, queue = event.queue ?? (event.waiting ? [event.waiting] : []);
  let text = "no command running";
  if (running) text = `running: ${label(running.action)} (from ${running.source})`;
  else if (orbit) text = `running: circle (from ${orbit.source}): orbiting`;
  if (queue.length) text += `; next: ${queue.map((i) => `${label(i.action)} (from ${i.source})`).join(", ")}`;
  const news = d.status_text && Date.now() / 1000 - d.status_text_time < NEWS_S;
  if (news) text += ` · autopilot: “${d.status_text}”`;
  $("d-activity").textContent = text;
}

function showControl(control, refusals) {
  const on = control.gesture_control;
  $("control-summary").textContent =
    `gestures ${on ? "ON" : "off"} · ${control.controller ? `${control.controller} in control` : "nobody in control"}`;
  $("control-summary").dataset.state = on ? "live" : "";
  const button = $("gestures");
  button.textContent = on ? "Turn gestures off" : "Turn gestures on";
  button.dataset.on = String(on);
  const counts = Object.entries(refusals ?? {}).map(([why, n]) => `${why} ${n}`);
  $("gate-counts").textContent = `gate refusals: ${counts.length ? counts.join(" · ") : "none"}`;
}

function renderLog() {
  log.render(state.status?.running ?? state.status?.orbiting);
}

// -- drawing and rates --------------------------------------------------------------------------

function draw() {
  if (state.dirty && state.hello) {
    state.dirty = false;
    const now = clock();
    for (const user of state.users.values()) {
      const trail = user.trail.map((s) => s.p);
      const joint = user.decision?.joint ?? null;
      drawSkeleton(user.card.querySelector(".front"), user.joints, "front", joint, trail);
      drawSkeleton(user.card.querySelector(".top"), user.joints, "top", joint, trail);
      drawProbabilities(user.card.querySelector(".probabilities"), user.history, user.names,
        now, state.hello.settings.enter_threshold ?? 0, PLOT_SPAN_S);
    }
    const s = state.hello.settings;
    const running = state.status?.running;
    const positions = Object.fromEntries([...state.users.values()]
      .filter((u) => u.position).map((u) => [u.name, u.position]));
    $("user-key").textContent = Object.keys(positions).length ? "user (tracked)" : "user (configured)";
    drawMap($("map"), {
      radius: s.geofence_radius_m,
      drone: state.status?.drone?.field_ned ?? null,
      inAir: state.status?.drone?.in_air ?? false,
      path: state.path,
      users: positions,
      configuredUser: s.user_position_ned,
      target: running?.action === "summon" ? running.target_ned : null,
    });
  }
  requestAnimationFrame(draw);
}

let previous = { ...stats.totals }, previousAt = clock();
setInterval(() => {
  const now = clock(), seconds = now - previousAt;
  const parts = [];
  let total = 0;
  for (const type of TYPES) {
    const rate = (stats.totals[type] - previous[type]) / seconds;
    stats.rates[type] = rate;
    if (type !== "hello") total += rate;
    if (type !== "hello" && stats.totals[type]) parts.push(`${type} ${rate.toFixed(1)}/s`);
  }
  previous = { ...stats.totals };
  previousAt = now;
  const lag = stats.lags.length ? stats.lags[stats.lags.length - 1] * 1000 : null;
  $("rates").textContent = `stream: ${parts.join(" · ") || "nothing yet"} (total ${total.toFixed(1)}/s)`
    + (lag === null ? "" : `; status delay ${lag.toFixed(0)} ms`);
  for (const user of state.users.values()) showLastRecognised(user);
  state.dirty = true; // the plots scroll even when no event comes
}, 1000);

// -- helpers ----------------------------------------------------------------------------------

function label(name) {
  return String(name ?? "–").replace(/_/g, " ");
}

function handName(joint) {
  return { hand_right: "right hand", hand_left: "left hand" }[joint] ?? label(joint);
}

setupControl({ notice: $("notice"), userSelect: $("user-select"), status: () => state.status });
connect();
requestAnimationFrame(draw);
