// The 3-D view: scene, camera, renderer and the model's drawables. It knows nothing of the
// page or the connection: the app hands it a ModelDrawing once and the latest Frame before
// each render (STYLE: app apart from viewer).
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import type { Frame, ModelDrawing } from "../gen/myolive/v1/live_pb.js";
import { ForceArrows } from "./arrows.js";
import { makeGrid, makePlates } from "./floor.js";
import { PICK_STRIDE, pickSegment } from "./muscle-pick.js";
import { MuscleLines, MuscleRibbons, muscleWidth, type MuscleDrawable, type MuscleStyle } from "./muscles.js";
import { PALETTE } from "./palette.js";
import { estimatedMarkers, measuredPoints, PointCloud } from "./points.js";
import { ENVELOPE_LOOK, Skeleton, SLIM_LOOK, type SkeletonLook } from "./skeleton.js";

export type CameraPreset = "front" | "side" | "top" | "oblique";

/** Camera offsets from the target (x forward, y left, z up). */
const PRESETS: Record<CameraPreset, [number, number, number]> = {
  front: [3.4, 0, 0.25],
  side: [0, -3.4, 0.25],
  top: [-0.002, 0, 4.6],
  oblique: [2.6, -2.5, 1.1],
};

/** How the body is drawn: the skeleton's look, and thin muscle lines or tubes sized by their force. */
export interface SceneLook {
  skeleton: SkeletonLook;
  muscles: "thin" | "tubes";
}

/** The segments' envelopes with thin muscles (ModelScene's default; `?bones=envelopes` in the page). */
export const ENVELOPE_SCENE: SceneLook = { skeleton: ENVELOPE_LOOK, muscles: "thin" };
/** The page's default: slim bones, muscles as tubes in front of them. */
export const MUSCLE_SCENE: SceneLook = { skeleton: SLIM_LOOK, muscles: "tubes" };

/** Drawn width (m) of each muscle in ModelDrawing.muscle_names order, from its MuscleDrawing's force. */
export function muscleWidths(model: ModelDrawing): Float32Array {
  const force = new Map(model.muscles.map((m) => [m.name, m.maxIsometricForce]));
  return Float32Array.from(model.muscleNames, (name) => muscleWidth(force.get(name) ?? 0));
}

/** What a model's drawables are, apart from the renderer: unit-tested in Node. */
export class ModelScene {
  readonly root = new THREE.Group();
  readonly skeleton: Skeleton;
  /** Holds the skeleton: hidden to show the muscles alone. */
  readonly bones = new THREE.Group();
  readonly points: PointCloud;
  readonly markers: PointCloud;
  readonly muscles: MuscleDrawable;
  readonly arrows: ForceArrows;

  constructor(readonly model: ModelDrawing, muscleStyle: MuscleStyle = "lines", look: SceneLook = ENVELOPE_SCENE) {
    this.skeleton = new Skeleton(model, look.skeleton);
    this.points = measuredPoints(Math.max(64, 2 * model.markerNames.length));
    this.markers = estimatedMarkers(Math.max(1, model.markerNames.length));
    // A guess for the path sizes; MuscleLines doubles it if a frame needs more.
    const cap = Math.max(64, 6 * model.muscleNames.length);
    const tubes = look.muscles === "tubes";
    if (muscleStyle === "ribbons") this.muscles = tubes ? new MuscleRibbons(cap, 0.014, muscleWidths(model), true) : new MuscleRibbons(cap);
    else this.muscles = tubes ? new MuscleLines(cap, 0.018, true) : new MuscleLines(cap);
    this.arrows = new ForceArrows(model.feet.length);
    this.arrows.bodyMass = model.bodyMass;
    this.bones.add(this.skeleton.group);
    this.root.add(makePlates(model.forcePlates), this.bones, this.points.group, this.markers.group,
      this.muscles.group, this.arrows.group);
  }

  /** Writes a frame into the drawables' buffers (no allocation in the steady state). */
  apply(f: Frame): void {
    this.skeleton.apply(f.bodyPositions, f.bodyRotations);
    this.points.apply(f.points, f.pointLabels);
    this.markers.apply(f.markers);
    this.muscles.apply(f.musclePoints, f.musclePointCounts, f.muscleActivations);
    this.arrows.apply(f.feet);
  }

  /** Frees the GPU buffers (a new Hello after a reconnect brings a new model). */
  dispose(): void {
    this.root.traverse((o) => {
      const m = o as THREE.Mesh;
      m.geometry?.dispose();
      const mat = m.material as THREE.Material | THREE.Material[] | undefined;
      if (Array.isArray(mat)) mat.forEach((x) => x.dispose());
      else mat?.dispose();
    });
    this.arrows.measured.dispose(); // either arrow material may be on no mesh just now
    this.arrows.estimated.dispose();
  }

  /** The pelvis (root body) position of the last frame, or null. */
  rootPosition(out: THREE.Vector3): THREE.Vector3 | null {
    if (this.skeleton.visibleBodies === 0) return null;
    const j = this.skeleton.jointPositions;
    return out.set(j[0], j[1], j[2]);
  }
}

export interface RenderStats {
  renders: number;
  renderFps: number;
  /** Mean time of applying a frame to the scene, ms, since the last reset. */
  applyMs: number;
  /** Mean CPU time of renderer.render(), ms. */
  renderMs: number;
  drawCalls: number;
  triangles: number;
}

/** True when WebGL is rendered in software (SwiftShader, llvmpipe): no MSAA there, it halves the frame rate. */
export function isSoftwareGL(): boolean {
  try {
    const gl = document.createElement("canvas").getContext("webgl2");
    if (!gl) return false;
    const ext = gl.getExtension("WEBGL_debug_renderer_info");
    const name = String(ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    gl.getExtension("WEBGL_lose_context")?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(name);
  } catch {
    return false;
  }
}

export class Viewer {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  model: ModelScene | null = null;
  follow = true;
  private bonesShown = true;
  private pickScreen = new Float32Array(0);
  private readonly pickTmp = new THREE.Vector3();
  readonly stats: RenderStats = { renders: 0, renderFps: 0, applyMs: 0, renderMs: 0, drawCalls: 0, triangles: 0 };
  private applyTotal = 0;
  private applyCount = 0;
  private renderTotal = 0;
  private fpsWindowStart = performance.now();
  private fpsWindowRenders = 0;
  private readonly lastRoot = new THREE.Vector3(0, 0, 0.9);
  private readonly rootTmp = new THREE.Vector3();
  private readonly delta = new THREE.Vector3();
  private readonly resizeObserver: ResizeObserver;

  readonly antialias: boolean;

  readonly muscleStyle: MuscleStyle;

  readonly look: SceneLook;

  /**
   * antialias: MSAA; muscles: wide lines (LineSegments2) or ribbons. Defaults: MSAA and wide
   * lines on a GPU; in software GL neither (each costs several ms per frame there).
   */
  constructor(private readonly canvas: HTMLCanvasElement, options: { antialias?: boolean; muscles?: MuscleStyle; look?: SceneLook } = {}) {
    const software = isSoftwareGL();
    this.antialias = options.antialias ?? !software;
    this.muscleStyle = options.muscles ?? (software ? "ribbons" : "lines");
    this.look = options.look ?? MUSCLE_SCENE;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: this.antialias, powerPreference: "high-performance" });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.scene.background = new THREE.Color(PALETTE.background);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 100);
    this.camera.up.set(0, 0, 1); // z up, before the controls read it
    this.camera.position.set(2.6, -2.5, 2.0);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = true;
    this.controls.target.copy(this.lastRoot);
    this.controls.maxDistance = 30;

    const hemi = new THREE.HemisphereLight(0xffffff, 0x404850, 2.2);
    hemi.position.set(0, 0, 1);
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -2, 5);
    this.scene.add(hemi, sun, makeGrid());
    this.setPreset("oblique");

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(canvas.parentElement ?? canvas);
    this.resize();
  }

  setModel(model: ModelDrawing): void {
    if (this.model) {
      this.scene.remove(this.model.root);
      this.model.dispose();
    }
    this.model = new ModelScene(model, this.muscleStyle, this.look);
    this.model.bones.visible = this.bonesShown;
    this.scene.add(this.model.root);
    this.resize();
  }

  /** Shows or hides the skeleton (the muscles, markers and arrows stay). */
  set bones(on: boolean) {
    this.bonesShown = on;
    if (this.model) this.model.bones.visible = on;
  }

  get bones(): boolean {
    return this.bonesShown;
  }

  /**
   * The muscle drawn under (x, y) (CSS px from the canvas's top left) in the last render, as
   * an index into ModelDrawing.muscle_names; −1 if none.
   */
  pickMuscle(x: number, y: number): number {
    const n = this.projectMuscles();
    if (n === 0) return -1;
    const k = pickSegment(this.pickScreen, n, x, y);
    return k < 0 ? -1 : this.model!.muscles.segmentMuscle[k];
  }

  /**
   * The middle of a muscle's longest segment on the screen (CSS px from the canvas's top
   * left), of muscle `muscle` or of any (−1); null if none is drawn. For tests and tours.
   */
  muscleScreenPoint(muscle = -1): { x: number; y: number; muscle: number } | null {
    const n = this.projectMuscles();
    const s = this.pickScreen;
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    let best = -1, bestLen = 0;
    for (let k = 0; k < n; k++) {
      const o = PICK_STRIDE * k;
      if (muscle >= 0 && this.model!.muscles.segmentMuscle[k] !== muscle) continue;
      const mx = (s[o] + s[o + 2]) / 2, my = (s[o + 1] + s[o + 3]) / 2;
      if (mx < 0 || my < 0 || mx > w || my > h || Math.abs(s[o + 4]) > 1) continue;
      const len = Math.hypot(s[o + 2] - s[o], s[o + 3] - s[o + 1]);
      if (len > bestLen) { bestLen = len; best = k; }
    }
    if (best < 0) return null;
    const o = PICK_STRIDE * best;
    return { x: (s[o] + s[o + 2]) / 2, y: (s[o + 1] + s[o + 3]) / 2, muscle: this.model!.muscles.segmentMuscle[best] };
  }

  /** Projects the drawn muscle segments into pickScreen; returns how many. */
  private projectMuscles(): number {
    const m = this.model?.muscles;
    if (!m || m.segments === 0) return 0;
    const n = m.segments;
    if (this.pickScreen.length < PICK_STRIDE * n) this.pickScreen = new Float32Array(PICK_STRIDE * 2 * n);
    const out = this.pickScreen;
    const seg = m.buffers.positions;
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    const v = this.pickTmp;
    // Pixels per metre at distance d: h / (2 tan(fov/2) d).
    const perMetre = h / (2 * Math.tan((this.camera.fov * Math.PI) / 360));
    const cam = this.camera.position;
    for (let k = 0; k < n; k++) {
      const i = 6 * k, o = PICK_STRIDE * k;
      v.set(seg[i], seg[i + 1], seg[i + 2]).project(this.camera);
      out[o] = ((v.x + 1) / 2) * w; out[o + 1] = ((1 - v.y) / 2) * h; out[o + 4] = v.z;
      v.set(seg[i + 3], seg[i + 4], seg[i + 5]).project(this.camera);
      out[o + 2] = ((v.x + 1) / 2) * w; out[o + 3] = ((1 - v.y) / 2) * h; out[o + 5] = v.z;
      const dist = Math.hypot((seg[i] + seg[i + 3]) / 2 - cam.x, (seg[i + 1] + seg[i + 4]) / 2 - cam.y, (seg[i + 2] + seg[i + 5]) / 2 - cam.z);
      out[o + 6] = (m.halfWidth(m.segmentMuscle[k]) * perMetre) / Math.max(dist, 1e-3);
    }
    return n;
  }

  setPreset(p: CameraPreset): void {
    const o = PRESETS[p];
    const t = this.controls.target;
    this.camera.position.set(t.x + o[0], t.y + o[1], t.z + o[2]);
    this.camera.lookAt(t);
    this.controls.update();
  }

  applyFrame(f: Frame): void {
    if (!this.model) return;
    const t0 = performance.now();
    this.model.apply(f);
    if (this.follow) this.followRoot();
    this.applyTotal += performance.now() - t0;
    this.applyCount++;
  }

  render(): void {
    const t0 = performance.now();
    this.controls.update();
    this.model?.muscles.beforeRender(this.camera);
    this.renderer.render(this.scene, this.camera);
    const now = performance.now();
    this.renderTotal += now - t0;
    this.stats.renders++;
    this.fpsWindowRenders++;
    this.stats.drawCalls = this.renderer.info.render.calls;
    this.stats.triangles = this.renderer.info.render.triangles;
    const span = now - this.fpsWindowStart;
    if (span >= 1000 || (this.stats.renderFps === 0 && span >= 250)) {
      this.stats.renderFps = (this.fpsWindowRenders * 1000) / span;
      if (span >= 1000) {
        this.fpsWindowStart = now;
        this.fpsWindowRenders = 0;
      }
    }
    this.stats.applyMs = this.applyCount ? this.applyTotal / this.applyCount : 0;
    this.stats.renderMs = this.stats.renders ? this.renderTotal / this.stats.renders : 0;
  }

  resetStats(): void {
    this.applyTotal = this.applyCount = this.renderTotal = 0;
    this.stats.renders = 0;
  }

  /** Screen box (CSS px, relative to the canvas) around the joint centres, or null. */
  bodyScreenBox(): { x0: number; y0: number; x1: number; y1: number } | null {
    const sk = this.model?.skeleton;
    if (!sk || sk.visibleBodies === 0) return null;
    const w = this.canvas.clientWidth;
    const h = this.canvas.clientHeight;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    const v = this.rootTmp;
    for (let i = 0; i < sk.visibleBodies; i++) {
      v.set(sk.jointPositions[3 * i], sk.jointPositions[3 * i + 1], sk.jointPositions[3 * i + 2]).project(this.camera);
      const x = ((v.x + 1) / 2) * w;
      const y = ((1 - v.y) / 2) * h;
      x0 = Math.min(x0, x); x1 = Math.max(x1, x);
      y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    }
    return { x0, y0, x1, y1 };
  }

  resize(): void {
    const parent = this.canvas.parentElement;
    const w = Math.max(1, parent ? parent.clientWidth : this.canvas.clientWidth);
    const h = Math.max(1, parent ? parent.clientHeight : this.canvas.clientHeight);
    this.renderer.setSize(w, h, true);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    const pr = this.renderer.getPixelRatio();
    this.model?.muscles.setResolution(w * pr, h * pr);
  }

  /** Moves target and camera with the pelvis in the floor plane, so a walking subject stays in view. */
  private followRoot(): void {
    const r = this.model?.rootPosition(this.rootTmp);
    if (!r) return;
    this.delta.set(r.x - this.lastRoot.x, r.y - this.lastRoot.y, 0);
    if (this.delta.lengthSq() > 25) this.delta.set(0, 0, 0); // a jump of > 5 m: re-initialisation, don't fly off
    this.controls.target.add(this.delta);
    this.camera.position.add(this.delta);
    this.lastRoot.set(r.x, r.y, this.lastRoot.z);
  }
}
