// The console's buttons and keys. STOP needs no token and answers Space and Escape from
// anywhere on the page (Space not while typing in a field); everything else sends the
// operator token typed into the page, and says what the service answered, refusals too.
// The same field takes a read token, enough to watch (the event stream and camera views need
// one of the two whenever the service has a token). The token stays in this tab only
// (sessionStorage), never in the address or on disk.

const TOKEN_KEY = "pantomime-token";

/** The headers a read sends: the typed token, if any. */
export function readHeaders() {
  const secret = sessionStorage.getItem(TOKEN_KEY) ?? "";
  return secret ? { Authorization: `Bearer ${secret}` } : {};
}

export function setupControl({ notice, userSelect, status }) {
  const $ = (id) => document.getElementById(id);
  const token = $("token");
  token.value = sessionStorage.getItem(TOKEN_KEY) ?? "";
  let typed = null;
  token.addEventListener("input", () => {
    sessionStorage.setItem(TOKEN_KEY, token.value.trim());
    clearTimeout(typed); // reconnect once typing pauses, not at every key
    typed = setTimeout(() => window.dispatchEvent(new Event("pantomime-token")), 300);
  });
  $("control").addEventListener("submit", (event) => event.preventDefault());

  function say(kind, text) {
    notice.dataset.kind = kind;
    notice.textContent = text;
  }

  async function post(path, what, body = null, { withToken = true } = {}) {
    const headers = { "Content-Type": "application/json", "X-Pantomime-Client": "console" };
    const secret = token.value.trim();
    if (withToken && secret) headers.Authorization = `Bearer ${secret}`;
    let reply;
    try {
      reply = await fetch(new URL(`../control/${path}`, location.href), {
        method: "POST", headers, body: body === null ? undefined : JSON.stringify(body),
      });
    } catch {
      say("error", `${what}: not sent, the service cannot be reached`);
      return null;
    }
    const answer = await reply.json().catch(() => ({}));
    if (!reply.ok) {
      const detail = Array.isArray(answer.detail)
        ? answer.detail.map((d) => d.msg).join("; ") : answer.detail ?? reply.statusText;
      const hint = reply.status === 401 ? " Type the operator token above." : "";
      say("error", `${what} refused by the service (HTTP ${reply.status}): ${detail}.${hint}`);
      return null;
    }
    return answer;
  }

  let stopped = 0;
  async function stop(how) {
    const button = $("stop");
    button.classList.add("fired");
    setTimeout(() => button.classList.remove("fired"), 400);
    const answer = await post("stop", "STOP", null, { withToken: false });
    if (answer) {
      stopped += 1;
      say("stop", `STOP sent (${how}): gesture control off, the drone brakes and holds where it is.`
        + " A landing under way goes on.");
    }
  }

  $("stop").addEventListener("click", () => stop("button"));
  // Space would also press a focused button when released: take the key whole, both ways.
  const typing = (target) => target instanceof HTMLInputElement
    || target instanceof HTMLTextAreaElement || target instanceof HTMLSelectElement
    || target?.isContentEditable;
  window.addEventListener("keydown", (event) => {
    const space = event.key === " " && !typing(event.target);
    if (event.key === "Escape" || space) {
      event.preventDefault();
      event.stopPropagation();
      if (!event.repeat) stop(event.key === " " ? "Space" : "Escape");
    }
  }, { capture: true });
  window.addEventListener("keyup", (event) => {
    if (event.key === " " && !typing(event.target)) {
      event.preventDefault();
      event.stopPropagation();
    }
  }, { capture: true });

  $("land").addEventListener("click", async () => {
    const answer = await post("land", "LAND");
    if (answer) say("ok", "LAND sent: the drone lands where it is; gesture control is off.");
  });

  $("take").addEventListener("click", async () => {
    const user = userSelect.value;
    if (!user) {
      say("error", "Take control: nobody is tracked yet, so there is nobody to give it to.");
      return;
    }
    const answer = await post("take", `Take control for ${user}`, { user });
    if (!answer) return;
    if (answer.controller === user) say("ok", `${user} has control.`);
    else say("error", `Take control for ${user} refused: ${answer.controller} has it; release it first.`);
  });

  $("release").addEventListener("click", async () => {
    if (await post("release", "Release control")) say("ok", "Nobody has control now.");
  });

  $("gestures").addEventListener("click", async () => {
    const on = !(status()?.control.gesture_control ?? false);
    const answer = await post("gestures", `Gestures ${on ? "on" : "off"}`, { enabled: on });
    if (answer) {
      say("ok", `Gesture control ${answer.gesture_control ? "ON" : "off"}`
        + (answer.controller ? `: ${answer.controller}'s gestures fly the drone.` : " (nobody has control yet)."));
    }
  });

  return { stopped: () => stopped };
}
