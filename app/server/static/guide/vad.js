// Hands-free talking: a voice-activity detector over the 16 kHz PCM chunks the page gets.
// Frames of 20 ms are speech when their level is SPEECH_DB over the noise floor (the floor
// follows the quiet frames, never below FLOOR_MIN_DB). The detector arms only after
// ARM_MS of quiet, so speech already under way when listening starts is never sent cut;
// ONSET_MS of speech starts an utterance with PREROLL_MS of the audio before it (the
// first syllable's rise is below the threshold), and HANGOVER_MS of quiet ends it.
const FRAME = 320; // 20 ms at 16 kHz
const FRAME_MS = 20;
export const VAD = {
  SPEECH_DB: 12, FLOOR_MIN_DB: -65, ARM_MS: 600, ONSET_MS: 60,
  PREROLL_MS: 400, HANGOVER_MS: 600, MAX_MS: 20_000,
};

function levelDb(frame) {
  let sum = 0;
  for (let i = 0; i < frame.length; i++) sum += frame[i] * frame[i];
  const rms = Math.sqrt(sum / frame.length) / 32768;
  return 20 * Math.log10(Math.max(rms, 1e-6));
}

export class VoiceDetector {
  // onStart(prerollChunks), onAudio(chunk), onEnd(): chunks are Int16Array of 16 kHz PCM
  constructor({ onStart, onAudio, onEnd }) {
    Object.assign(this, { onStart, onAudio, onEnd });
    this.floor = null;
    this.quietMs = 0;
    this.loudMs = 0;
    this.inSpeech = false;
    this.spokenMs = 0;
    this.preroll = [];
    this.rest = new Int16Array(0);
    this.paused = false;
  }

  // Audio is dropped while paused (a transcript decoding); listening starts unarmed again.
  pause(paused) {
    this.paused = paused;
    if (paused) this.quietMs = 0;
  }

  feed(chunk) {
    const samples = new Int16Array(this.rest.length + chunk.length);
    samples.set(this.rest);
    samples.set(chunk, this.rest.length);
    let at = 0;
    for (; at + FRAME <= samples.length; at += FRAME) this.frame(samples.slice(at, at + FRAME));
    this.rest = samples.slice(at);
  }

  frame(frame) {
    if (this.paused) return;
    const db = levelDb(frame);
    if (this.floor === null) this.floor = Math.max(db, VAD.FLOOR_MIN_DB);
    const loud = db > Math.max(this.floor, VAD.FLOOR_MIN_DB) + VAD.SPEECH_DB;
    if (!loud) this.floor = Math.max(0.95 * this.floor + 0.05 * db, VAD.FLOOR_MIN_DB);
    if (this.inSpeech) return this.during(frame, loud);
    this.preroll.push(frame);
    const keep = VAD.PREROLL_MS / FRAME_MS;
    if (this.preroll.length > keep) this.preroll.splice(0, this.preroll.length - keep);
    if (!loud) {
      this.quietMs += FRAME_MS;
      this.loudMs = 0;
      return;
    }
    this.loudMs += FRAME_MS;
    if (this.quietMs < VAD.ARM_MS) {
      if (this.loudMs >= VAD.ONSET_MS) this.quietMs = 0; // speech while unarmed: wait for quiet
      return;
    }
    if (this.loudMs < VAD.ONSET_MS) return;
    this.inSpeech = true;
    this.spokenMs = VAD.PREROLL_MS;
    this.quietMs = 0;
    this.onStart(this.preroll.splice(0));
  }

  during(frame, loud) {
    this.onAudio(frame);
    this.spokenMs += FRAME_MS;
    this.quietMs = loud ? 0 : this.quietMs + FRAME_MS;
    if (this.quietMs >= VAD.HANGOVER_MS || this.spokenMs >= VAD.MAX_MS) this.finish();
  }

  finish() {
    this.inSpeech = false;
    this.loudMs = 0;
    this.onEnd();
  }
}
