// The review's transport bar: play/pause (also the space bar), a scrub slider, the speed, the
// position and the open trial's title. It drives the playback clock it is given and shows it
// once per display frame.
import { h, setText } from "../shared/dom.js";
import { formatTime, SPEEDS, type PlaybackClock } from "./playback.js";

export class Transport {
  readonly play = h("button#play", { type: "button", disabled: true, "aria-label": "play" }, "▶ Play");
  readonly scrub = h("input#scrub", { type: "range", min: "0", max: "0", step: "0.01", value: "0", disabled: true, "aria-label": "position" });
  readonly timeText = h("span.time#time", null, "–:–");
  readonly speed = h("select#speed", { "aria-label": "speed", disabled: true },
    ...SPEEDS.map((s) => h("option", { value: String(s), selected: s === 1 }, `${s}×`)));
  readonly title = h("span.trial-title#trial-title", null, "no trial open");
  readonly el = h("div.transport#transport", null, this.play, this.scrub, this.timeText, h("label", null, "speed ", this.speed), this.title);
  /** The reviewer holds the slider (the position does not move it meanwhile). */
  private dragging = false;
  private shownPlaying: boolean | null = null;

  /** clock: the open trial's (null: none); seek: jump to a time on the trial's clock (s). */
  constructor(clock: () => PlaybackClock | null, seek: (t: number) => void) {
    this.play.addEventListener("click", () => clock()?.toggle(performance.now()));
    this.scrub.addEventListener("input", () => {
      const c = clock();
      if (c) seek(c.start + parseFloat(this.scrub.value));
    });
    this.scrub.addEventListener("pointerdown", () => (this.dragging = true));
    window.addEventListener("pointerup", () => (this.dragging = false));
    this.speed.addEventListener("change", () => clock()?.setSpeed(parseFloat(this.speed.value)));
    window.addEventListener("keydown", (e) => {
      const c = clock();
      if (e.key === " " && c && !(e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement || e.target instanceof HTMLButtonElement)) {
        e.preventDefault();
        c.toggle(performance.now());
      }
    });
  }

  /** The chosen speed (×). */
  get chosenSpeed(): number {
    return parseFloat(this.speed.value);
  }

  /** A trial was opened: the slider spans it, from its start. */
  opened(clock: PlaybackClock): void {
    this.scrub.max = clock.duration.toFixed(2);
    this.scrub.value = "0";
    this.scrub.disabled = this.play.disabled = this.speed.disabled = false;
  }

  /** The position (and "loading" while frames are missing), play or pause. */
  show(clock: PlaybackClock, loading: boolean): void {
    const t = clock.time;
    if (!this.dragging) {
      const v = (t - clock.start).toFixed(2);
      if (this.scrub.value !== v) this.scrub.value = v;
    }
    setText(this.timeText, `${formatTime(t - clock.start)} / ${formatTime(clock.duration)}${clock.buffering || loading ? " · loading" : ""}`);
    if (this.shownPlaying !== clock.playing) {
      this.shownPlaying = clock.playing;
      setText(this.play, clock.playing ? "❚❚ Pause" : "▶ Play");
      this.play.setAttribute("aria-label", clock.playing ? "pause" : "play");
    }
  }
}
