// The console's command log: one row per intent the service handed the drone, filled in
// with what the drone adapter made of it (its CommandRecord: "ok", "failed: ...",
// "superseded ...", "refused: ..."), and one per behaviour the safety gate refused because
// the drone could not do it now ("refused: <why>"). Every intent gets exactly one record,
// so a record answers the oldest unanswered row with the same action, source and reason.

const KEEP = 500; // rows kept
const SHOWN = 60; // rows drawn, newest first

export class CommandLog {
  constructor(body, label) {
    this.body = body;
    this.label = label;
    this.rows = []; // {intent, result, duration}, oldest first
  }

  reset() {
    this.rows = [];
  }

  addIntent(intent) {
    this.rows.push({ intent, result: null });
    if (this.rows.length > KEEP) this.rows.shift();
  }

  /** A behaviour recognised and refused by the safety gate (the drone cannot do it now):
   * a row of its own, refused, with the reason in words. */
  addRefusal(event) {
    const intent = { action: event.behaviour, source: event.user, reason: "recognised", time: event.wall_time };
    this.rows.push({ intent, result: `refused: ${event.why || event.refusal}` });
    if (this.rows.length > KEEP) this.rows.shift();
  }

  addRecord(record) {
    const i = record.intent;
    const row = this.rows.find((r) => r.result === null && r.intent.action === i.action
      && r.intent.source === i.source && r.intent.reason === i.reason);
    if (row) Object.assign(row, { result: record.result, duration: record.duration_s });
    else this.rows.push({ intent: { ...i, time: record.started }, result: record.result, duration: record.duration_s });
  }

  /** Redraw the table; ``running`` is the intent the drone is carrying out, if any. */
  render(running) {
    const rows = this.rows.slice(-SHOWN).reverse().map((row) => {
      const action = cell(this.label(row.intent.action));
      if (row.intent.reason) {
        const why = document.createElement("span");
        why.className = "why";
        why.textContent = row.intent.reason;
        action.append(why);
      }
      const pending = running && running.action === row.intent.action
        && running.reason === row.intent.reason;
      let text = row.result ?? (pending ? "running…" : "requested");
      if (row.result === "ok" && row.duration !== undefined) text += ` (${row.duration.toFixed(1)} s)`;
      if (pending && row.result === "ok" && running.action === "circle") text += ": orbiting…";
      const result = cell(text);
      result.className = "result";
      result.dataset.kind = row.result === null ? "pending" : row.result.split(/[: ]/)[0];
      const time = new Date(row.intent.time * 1000).toLocaleTimeString([], { hour12: false });
      const tr = document.createElement("tr");
      tr.append(cell(time), action, cell(row.intent.source), result);
      return tr;
    });
    this.body.replaceChildren(...rows);
  }
}

function cell(text) {
  const td = document.createElement("td");
  td.textContent = text;
  return td;
}
