// AudioWorklet processor: the microphone at the context's rate, averaged down to 16 kHz
// mono and sent to the page as 16-bit PCM chunks of about 100 ms.
class Capture extends AudioWorkletProcessor {
  constructor() {
    super();
    this.ratio = sampleRate / 16000;
    this.carry = 0;
    this.sum = 0;
    this.count = 0;
    this.out = new Int16Array(1600);
    this.used = 0;
  }
  process(inputs) {
    const channels = inputs[0];
    if (!channels || channels.length === 0) return true;
    const frames = channels[0].length;
    for (let i = 0; i < frames; i++) {
      let value = 0;
      for (const channel of channels) value += channel[i];
      this.sum += value / channels.length;
      this.count += 1;
      this.carry += 1;
      if (this.carry >= this.ratio) {
        this.carry -= this.ratio;
        const sample = Math.max(-1, Math.min(1, this.sum / this.count));
        this.out[this.used++] = Math.round(sample * 32767);
        this.sum = 0;
        this.count = 0;
        if (this.used === this.out.length) {
          this.port.postMessage(this.out.buffer.slice(0));
          this.used = 0;
        }
      }
    }
    return true;
  }
}
registerProcessor("capture-16k", Capture);
