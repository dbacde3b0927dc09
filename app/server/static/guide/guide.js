// The guide page: push-to-talk (or hands-free, see vad.js) over /ws/sessions/{id}/speech,
// the transcript shown at once, corrected or applied; the session's events below. Reads ?session=ID (and ?token=T); a
// server with tokens that refuses the socket gets the guide token asked for, kept for the tab.
import { VoiceDetector } from "/guide/vad.js";

const TOKEN_KEY = "semantic_maps_guide_token";
const params = new URLSearchParams(location.search);
const session = params.get("session");
const token = params.get("token") || sessionStorage.getItem(TOKEN_KEY);
const $ = (id) => document.getElementById(id);
const base = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}`;
const query = token ? `?token=${encodeURIComponent(token)}` : "";
let socket, context, node, talking = false, streaming = false;
const detector = new VoiceDetector({
  onStart: (preroll) => {
    socket.send(JSON.stringify({ type: "start", auto_apply_above: autoApply() }));
    preroll.forEach((frame) => socket.send(frame.buffer));
    $("talk").classList.add("live");
    status("hearing speech…");
  },
  onAudio: (frame) => socket.send(frame.buffer),
  onEnd: () => {
    detector.pause(true); // until the transcript is back
    $("talk").classList.remove("live");
    socket.send(JSON.stringify({ type: "stop" }));
    status("decoding…");
  },
});

function status(text, refused = false) {
  $("status").textContent = text;
  $("status").className = refused ? "refused" : "";
}

function connect() {
  if (!session) return status("no session: open /guide?session=ID&token=TOKEN", true);
  socket = new WebSocket(`${base}/ws/sessions/${encodeURIComponent(session)}/speech${query}`);
  socket.binaryType = "arraybuffer";
  socket.onopen = async () => {
    try { await openMicrophone(); } catch (error) { return status(`no microphone: ${error}`, true); }
    status("ready: hold to talk");
    $("talk").disabled = false;
  };
  socket.onclose = (event) => {
    $("talk").disabled = true;
    if (event.code === 4401 || event.code === 4403) return askForToken(event.reason);
    status("disconnected", true);
  };
  socket.onmessage = (event) => show(JSON.parse(event.data));
  const events = new WebSocket(`${base}/ws/sessions/${encodeURIComponent(session)}/events${query}`);
  events.onmessage = (event) => {
    const e = JSON.parse(event.data);
    if (e.type !== "utterance" || e.status === "received") return;
    const item = document.createElement("li");
    item.textContent = `${e.status}: ${e.text}${e.detail ? " (" + e.detail + ")" : ""}`;
    item.dataset.status = e.status;
    $("events").prepend(item);
  };
}

function askForToken(reason) {
  status(`${reason || "the guide token is needed"}: enter it below`, true);
  $("sign-in").hidden = false;
  $("sign-in").onsubmit = (event) => {
    event.preventDefault();
    sessionStorage.setItem(TOKEN_KEY, $("token").value.trim());
    location.reload();
  };
}

function show(message) {
  if (message.type === "transcript" || message.type === "error") detector.pause(false);
  if (message.type === "error") return status(message.reason, true);
  if (message.type === "listening") return status("listening…");
  if (message.type === "applied") return status(`applied: ${message.text}`);
  if (message.type === "cancelled") { $("result").hidden = true; return status("discarded"); }
  if (message.type !== "transcript") return;
  const list = $("alternatives");
  list.replaceChildren();
  message.alternatives.forEach((alt, index) => {
    const item = document.createElement("li");
    item.textContent = `${alt.text} (${alt.confidence.toFixed(2)}, ${alt.model})`;
    if (message.choice && index === message.choice.index) item.className = "chosen";
    item.onclick = () => { $("text").value = alt.text; };
    list.append(item);
  });
  const choice = message.choice;
  $("text").value = choice ? choice.alternative.text : "";
  $("parse").textContent = choice
    ? (choice.parse.understood ? describe(choice.parse.clauses) : `not understood: ${choice.parse.reason}`)
    : "heard nothing";
  $("result").hidden = false;
  $("apply").disabled = message.applied;
  status(message.applied ? `applied: ${choice.alternative.text}` : "check and apply");
}

function describe(clauses) {
  return clauses.map((c) => c.kind === "egocentric"
    ? `here is ${c.figure}`
    : `${c.figure} ${c.relation} ${c.landmark}${c.side ? " (" + c.side + ")" : ""}`).join("; ");
}

async function openMicrophone() {
  // opened once the socket is up, so a press streams at once (opening takes a moment)
  if (context) return;
  const audio = { channelCount: 1, echoCancellation: false, noiseSuppression: false, autoGainControl: false };
  const stream = await navigator.mediaDevices.getUserMedia({ audio }); // raw: the recognizer wants it
  context = new AudioContext();
  await context.audioWorklet.addModule("/guide/capture.js");
  node = new AudioWorkletNode(context, "capture-16k");
  node.port.onmessage = (event) => {
    if (socket.readyState !== WebSocket.OPEN) return;
    if ($("handsfree").checked) detector.feed(new Int16Array(event.data));
    else if (streaming) socket.send(event.data);
  };
  context.createMediaStreamSource(stream).connect(node);
}

async function startTalking() {
  if (talking || $("handsfree").checked || !socket || socket.readyState !== WebSocket.OPEN) return;
  talking = true;
  $("talk").classList.add("live");
  await openMicrophone();
  await context.resume();
  socket.send(JSON.stringify({ type: "start", auto_apply_above: autoApply() }));
  streaming = true; // frames only between start and stop
  if (!talking) stopTalking(true); // released while the microphone was opening
}

function autoApply() {
  return $("auto").checked ? Number($("threshold").value) : null;
}

async function handsFree() {
  // a click: the gesture that lets the audio context run; push-to-talk is off meanwhile
  const on = $("handsfree").checked;
  $("talk").disabled = on;
  if (on) { detector.pause(false); await context.resume(); status("hands-free: listening for speech"); }
  else {
    if (detector.inSpeech) detector.finish(); // turned off mid-utterance: send what was said
    status("ready: hold to talk");
  }
}

function stopTalking(late = false) {
  if (!streaming) { talking = false; return; }
  if (!talking && !late) return;
  talking = false;
  streaming = false;
  $("talk").classList.remove("live");
  socket.send(JSON.stringify({ type: "stop" }));
  status("decoding…");
}

$("handsfree").addEventListener("change", handsFree);
$("talk").addEventListener("pointerdown", startTalking);
$("talk").addEventListener("pointerup", stopTalking);
$("talk").addEventListener("pointerleave", stopTalking);
document.addEventListener("keydown", (e) => { if (e.code === "Space" && !e.repeat && e.target.tagName !== "INPUT") { e.preventDefault(); startTalking(); } });
document.addEventListener("keyup", (e) => { if (e.code === "Space" && e.target.tagName !== "INPUT") { e.preventDefault(); stopTalking(); } });
$("correct").addEventListener("submit", (e) => {
  e.preventDefault();
  socket.send(JSON.stringify({ type: "apply", text: $("text").value }));
  $("apply").disabled = true;
});
$("cancel").addEventListener("click", () => socket.send(JSON.stringify({ type: "cancel" })));
window.guide = { startTalking, stopTalking };
connect();
