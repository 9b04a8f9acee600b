// The views linked to one wall point { segment, u, v }: the endoluminal 3D view looking at it, the three MPR
// planes through it, the outside overview. All images come from the server. The 3D view can
// move along and around the colon; every move moves the marker on the flattened image too.
import { getJson, imageUrl, studyPath } from './api.js';

const STEP_ALONG_MM = 10;   // of wall, per move along the colon
const STEP_AROUND_MM = 8;   // of wall, per turn

export class LinkedViews {
  constructor(flat, onMoved, onError) {
    this.flat = flat;
    this.onMoved = onMoved;
    this.onError = onError;
    this.window = 'soft';
    this.point = null;
    this.generation = 0;
    document.querySelectorAll('[data-move]').forEach((button) =>
      button.addEventListener('click', () => this.move(button.dataset.move)));
    document.querySelectorAll('[data-window]').forEach((button) =>
      button.addEventListener('click', () => this.setWindow(button.dataset.window)));
  }

  setWindow(window) {
    this.window = window;
    document.querySelectorAll('[data-window]').forEach((b) =>
      b.classList.toggle('on', b.dataset.window === window));
    if (this.point) this.showMprs(this.generation);
  }

  // Steps the 3D view's target: 'forward'/'back' along the colon, 'left'/'right' around it.
  move(direction) {
    if (!this.point) return;
    const scale = this.flat.wallScaleAt(this.point);  // wall mm per rectangle mm
    let { segment, u, v } = this.point;
    const { width_mm: width, height_mm: height } = this.flat.frame(segment).ruler;
    if (direction === 'forward') v = Math.min(height, v + STEP_ALONG_MM / scale);
    if (direction === 'back') v = Math.max(0, v - STEP_ALONG_MM / scale);
    if (direction === 'left') u = (u - STEP_AROUND_MM / scale + width) % width;
    if (direction === 'right') u = (u + STEP_AROUND_MM / scale) % width;
    const point = { segment, u, v };
    this.show(point);
    this.onMoved(point);
  }

  // Shows the views of a colon point { segment, u, v }.
  async show(point) {
    const generation = ++this.generation;
    this.point = { ...point };
    const query = this.flat.pointQuery(point);
    try {
      const wall = await getJson(studyPath(this.flat.studyId, `/map${query}`));
      if (generation !== this.generation) return;
      document.getElementById('where').textContent = [
        `segment ${wall.segment}`, wall.anatomy ? wall.anatomy.replace('_', ' ') : null,
        `${((wall.colon_mm ?? wall.arclength_mm) / 10).toFixed(1)} cm from the anal verge`,
      ].filter(Boolean).join(' · ');
      this.point.wall = wall;
      await Promise.all([
        this.setImage('view3d', `/view3d${query}&width=384&height=384`, generation),
        this.setImage('overview', `/overview${query}&width=256&height=256`, generation),
        this.showMprs(generation),
      ]);
    } catch (e) {
      this.onError(e);
    }
  }

  showMprs(generation) {
    const query = `${this.flat.pointQuery(this.point)}&size=256&window=${this.window}`;
    return Promise.all(['axial', 'coronal', 'sagittal'].map((plane) =>
      this.setImage(`mpr-${plane}`, `/mpr${query}&plane=${plane}`, generation)));
  }

  async setImage(id, rest, generation) {
    const url = await imageUrl(studyPath(this.flat.studyId, rest));
    const image = document.getElementById(id);
    if (generation !== this.generation) {
      URL.revokeObjectURL(url);
      return;
    }
    if (image.src.startsWith('blob:')) URL.revokeObjectURL(image.src);
    image.src = url;
  }
}
