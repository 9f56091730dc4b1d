// The 3D view (three.js): every drone's route as a polyline in its colour
// and a camera frustum at each viewpoint, in the planning CRS (metres, x
// east, y north, z up) relative to the first waypoint so that float32
// vertex positions keep millimetres. Renders on demand (on a change or a
// camera move), never in a busy loop, so the page stays responsive.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import type { MissionView } from './geo';

/**
 * Unit view direction of a camera with true heading `headingDeg` (clockwise
 * from north) and gimbal pitch `pitchDeg` (0 horizontal, -90 nadir), in
 * x-east / y-north / z-up.
 */
export function viewDirection(headingDeg: number, pitchDeg: number): [number, number, number] {
  const h = (headingDeg * Math.PI) / 180;
  const p = (pitchDeg * Math.PI) / 180;
  return [Math.sin(h) * Math.cos(p), Math.cos(h) * Math.cos(p), Math.sin(p)];
}

/**
 * The five corners (apex, then the far rectangle) of a frustum `depth`
 * metres long with the given half-angles, looking along viewDirection.
 */
export function frustumCorners(
  apex: [number, number, number],
  headingDeg: number,
  pitchDeg: number,
  depth: number,
  halfH = 0.55,
  halfV = 0.4,
): [number, number, number][] {
  const d = new THREE.Vector3(...viewDirection(headingDeg, pitchDeg));
  // Image "right" is the horizontal perpendicular of the heading, so a nadir
  // view keeps its long side across the track.
  const h = (headingDeg * Math.PI) / 180;
  const right = new THREE.Vector3(Math.cos(h), -Math.sin(h), 0);
  const up = new THREE.Vector3().crossVectors(right, d).normalize();
  const a = new THREE.Vector3(...apex);
  const c = a.clone().addScaledVector(d, depth);
  const w = Math.tan(halfH) * depth;
  const v = Math.tan(halfV) * depth;
  const pts = [a];
  for (const [sx, sy] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
    pts.push(c.clone().addScaledVector(right, sx * w).addScaledVector(up, sy * v));
  }
  return pts.map((p) => [p.x, p.y, p.z]);
}

export class View3D {
  private renderer: THREE.WebGLRenderer;
  private scene = new THREE.Scene();
  private camera: THREE.PerspectiveCamera;
  private controls: OrbitControls;
  private group = new THREE.Group();
  private frame = 0;
  /** Counts for tests: routes and frustums in the scene. */
  counts = { routes: 0, frustums: 0 };

  constructor(private readonly container: HTMLElement) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio));
    this.renderer.setClearColor(0xf4f4f0);
    container.append(this.renderer.domElement);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.5, 20000);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-150, -150, 150);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    this.scene.add(this.group);
    this.scene.add(new THREE.AxesHelper(10));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender(): void {
    if (this.frame) return;
    this.frame = requestAnimationFrame(() => {
      this.frame = 0;
      this.renderer.render(this.scene, this.camera);
    });
  }

  show(missions: MissionView[]): void {
    for (const c of [...this.group.children]) {
      this.group.remove(c);
      c.traverse((o) => {
        const g = (o as THREE.Line).geometry;
        if (g) g.dispose();
      });
    }
    this.counts = { routes: 0, frustums: 0 };
    const first = missions.find((m) => m.waypoints.length)?.waypoints[0]?.xyz;
    if (!first) {
      this.requestRender();
      return;
    }
    const origin = first;
    const rel = (p: [number, number, number]): [number, number, number] => [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
    const box = new THREE.Box3();
    for (const m of missions) {
      const colour = new THREE.Color(m.colour);
      const pts = m.waypoints.map((w) => new THREE.Vector3(...rel(w.xyz)));
      if (pts.length >= 2) {
        const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: colour }));
        line.name = `route-${m.uav}`;
        this.group.add(line);
        this.counts.routes += 1;
        for (const p of pts) box.expandByPoint(p);
      }
      const seg: number[] = [];
      for (const w of m.waypoints) {
        if (w.role !== 'survey') continue;
        const c = frustumCorners(rel(w.xyz), w.headingDeg, w.gimbalPitchDeg, 4);
        for (let i = 1; i <= 4; i++) seg.push(...c[0], ...c[i]);
        for (let i = 1; i <= 4; i++) seg.push(...c[i], ...c[(i % 4) + 1]);
        this.counts.frustums += 1;
      }
      if (seg.length) {
        const g = new THREE.BufferGeometry();
        g.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
        const f = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: colour, transparent: true, opacity: 0.7 }));
        f.name = `frustums-${m.uav}`;
        this.group.add(f);
      }
    }
    if (!box.isEmpty()) {
      const centre = box.getCenter(new THREE.Vector3());
      const size = Math.max(20, box.getSize(new THREE.Vector3()).length());
      this.controls.target.copy(centre);
      this.camera.position.set(centre.x - size * 0.6, centre.y - size * 0.8, centre.z + size * 0.7);
      this.camera.far = size * 20;
      this.camera.updateProjectionMatrix();
      this.controls.update();
    }
    this.requestRender();
  }
}
