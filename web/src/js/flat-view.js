// The flattened colon as one deep-zoom IIIF image, laid out the way readers scan it: a
// horizontal strip, rectum on the left, cecum on the right. Under it a ruler of centimetres along
// the centerline; over it a scale bar for the place in view (a conformal map's scale varies
// along the colon, so the bar follows the position as well as the zoom).
//
// Coordinates: the server's image has u (around, mm of the rectangle) along x and v (along the
// colon) along y; the viewer turns it by 270° so that v runs left to right. Its columns span
// u ∈ [−band, W + band] (the ruler's image_u_mm): the wall repeats across the cut, so a finding
// on the cut is whole once; thin lines mark the true cut at u = 0 and u = W.
/* global OpenSeadragon */
import { authHeaders, getJson } from './api.js';

const ROTATION = 270;
const NICE_MM = [1, 2, 5, 10, 20, 50, 100, 200, 500];

export class FlatView {
  constructor(element, rulerCanvas, scaleElement) {
    this.element = element;
    this.rulerCanvas = rulerCanvas;
    this.scaleElement = scaleElement;
    this.viewer = null;
    this.info = null;
    this.ruler = null;
    this.mode = 'default';
    this.segment = 1;    // the flattened segment shown (its id in the study's layout)
    this.layout = null;  // the study record's layout: every segment and gap, in order
    this.onClick = () => {};
    this.overlays = new Map();  // key -> element
  }

  // Shows one flattened segment of the study (each segment is its own IIIF image, `{id}-{k}`).
  async open(studyId, mode = this.mode, segment = this.segment) {
    const same = studyId === this.studyId && segment === this.segment;
    this.studyId = studyId;
    this.mode = mode;
    this.segment = segment;
    const [info, ruler] = await Promise.all([
      getJson(`/iiif/3/${studyId}-${segment}/info.json`),
      getJson(`/api/v1/studies/${studyId}/ruler?bands=2048&segment=${segment}`),
    ]);
    this.info = info;
    this.ruler = ruler;
    if (!this.viewer) this.createViewer();
    this.viewer.setAjaxHeaders(authHeaders());
    const bounds = same && this.viewer.world.getItemCount() ? this.viewer.viewport.getBounds() : null;
    this.viewer.open(this.tileSource());
    this.viewer.addOnceHandler('open', () => {
      if (bounds) this.viewer.viewport.fitBounds(bounds, true);
      for (const [key, element] of this.overlays) this.placeOverlay(key, element);
      this.markCut();
    });
  }

  setMode(mode) {
    if (mode !== this.mode && this.studyId) this.open(this.studyId, mode);
  }

  // The query naming a point (u, v) of the segment shown, for the linked views.
  pointQuery(u, v) {
    return `?segment=${this.segment}&u=${u.toFixed(3)}&v=${v.toFixed(3)}`;
  }

  // Centerline mm from the rectum end of the whole colon at v of the segment shown.
  colonAt(v) {
    return interpolate(this.ruler.v_mm, this.ruler.colon_mm || this.ruler.arclength_mm, v);
  }

  // The render mode is the IIIF quality (info.json's extraQualities); endoluminal is default.
  tileSource() {
    return new OpenSeadragon.IIIFTileSource({ ...this.info, tileFormat: 'jpg', tileQuality: this.mode });
  }

  createViewer() {
    this.viewer = OpenSeadragon({
      element: this.element,
      prefixUrl: 'vendor/openseadragon/images/',
      degrees: ROTATION,
      drawer: 'canvas',  // works on every client, GPU or not (headless Chromium has no WebGL)
      showNavigator: true,
      navigatorPosition: 'TOP_RIGHT',
      navigatorHeight: '48px',
      navigatorWidth: '420px',
      navigatorAutoFade: false,  // the minimap stays: it is where the reader is on the colon
      showNavigationControl: false,
      showRotationControl: false,
      loadTilesWithAjax: true,
      ajaxHeaders: authHeaders(),
      visibilityRatio: 0.5,
      constrainDuringPan: true,
      minZoomImageRatio: 0.8,
      maxZoomPixelRatio: 3,
      gestureSettingsMouse: { clickToZoom: false, dblClickToZoom: true },
      crossOriginPolicy: false,
    });
    this.viewer.addHandler('canvas-click', (event) => {
      if (!event.quick) return;
      const uv = this.uvAtPixel(event.position);
      if (uv) this.onClick(uv, event.originalEvent);
    });
    this.viewer.addHandler('update-viewport', () => this.drawRuler());
    this.viewer.addHandler('resize', () => this.drawRuler());
  }

  // (u, v) in mm at a pixel of the viewer element, or null off the image. In the overlap band
  // u is below 0 or above W: the server resolves it to the twin's wall point.
  uvAtPixel(pixel) {
    const point = this.viewer.viewport.pointFromPixel(pixel);
    const image = this.viewer.viewport.viewportToImageCoordinates(point);
    if (image.x < 0 || image.y < 0 || image.x > this.info.width || image.y > this.info.height)
      return null;
    return { u: this.ruler.image_u_mm[0] + image.x * this.mmPerPixelU(),
             v: image.y * this.mmPerPixel() };
  }

  // Image columns per mm of u (the band included) and rows per mm of v: equal but for rounding.
  mmPerPixelU() {
    return (this.ruler.image_u_mm[1] - this.ruler.image_u_mm[0]) / this.info.width;
  }

  mmPerPixel() {
    return this.ruler.height_mm / this.info.height;
  }

  viewportPoint(u, v) {
    return this.viewer.viewport.imageToViewportCoordinates(
      (u - this.ruler.image_u_mm[0]) / this.mmPerPixelU(), v / this.mmPerPixel());
  }

  // The true cut, u = 0 and u = W, as thin lines the length of the colon (a rectangle 0.1 mm
  // wide in u — OpenSeadragon cannot turn one of no width; its bounding box on screen, turned
  // with the image, is a line styled by CSS).
  markCut() {
    for (const u of [0, this.ruler.width_mm]) {
      const key = `cut-${u === 0 ? 'start' : 'end'}`;
      let element = this.overlays.get(key);
      if (!element) {
        element = document.createElement('div');
        element.className = 'cut-line';
        element.dataset.key = key;
        element.title = 'the cut: the image repeats the wall beyond this line';
        this.overlays.set(key, element);
      }
      element.dataset.cutU = u;
      this.placeOverlay(key, element);
    }
  }

  elementX(v) {
    const point = this.viewportPoint(this.ruler.width_mm / 2, v);
    return this.viewer.viewport.pixelFromPoint(point, true).x;
  }

  // A marker (an element) at (u, v); the same key moves it. A point near the cut shows twice in
  // the image (once in the overlap band), and so does its marker.
  mark(key, u, v, className) {
    this.markOne(key, u, v, className);
    const twin = this.twinU(u);
    if (twin === null) this.unmarkOne(`${key}~twin`);
    else this.markOne(`${key}~twin`, twin, v, className);
  }

  // The other u at which the image shows the wall point at u, or null: u ± W inside
  // image_u_mm.
  twinU(u) {
    if (!this.ruler) return null;
    const [lo, hi] = this.ruler.image_u_mm, w = this.ruler.width_mm;
    const twin = [u + w, u - w].find((t) => t >= lo && t <= hi);
    return twin === undefined ? null : twin;
  }

  markOne(key, u, v, className) {
    let element = this.overlays.get(key);
    if (!element) {
      element = document.createElement('div');
      element.dataset.key = key;
      this.overlays.set(key, element);
    }
    element.className = className;
    element.dataset.u = u;
    element.dataset.v = v;
    this.placeOverlay(key, element);
  }

  placeOverlay(key, element) {
    if (!this.viewer || !this.viewer.world.getItemCount()) return;
    if (element.dataset.cutU !== undefined) return this.placeCutLine(element);
    const location = this.viewportPoint(Number(element.dataset.u), Number(element.dataset.v));
    if (this.viewer.getOverlayById(element)) this.viewer.updateOverlay(element, location);
    else this.viewer.addOverlay({ element, location, placement: OpenSeadragon.Placement.CENTER });
  }

  placeCutLine(element) {
    const u = Number(element.dataset.cutU);
    const top = this.viewportPoint(u, 0), bottom = this.viewportPoint(u + 0.1, this.ruler.height_mm);
    const location = new OpenSeadragon.Rect(top.x, top.y, bottom.x - top.x, bottom.y - top.y);
    if (this.viewer.getOverlayById(element)) this.viewer.removeOverlay(element);
    this.viewer.addOverlay({ element, location,
                             rotationMode: OpenSeadragon.OverlayRotationMode.BOUNDING_BOX });
  }

  unmark(key) {
    this.unmarkOne(key);
    this.unmarkOne(`${key}~twin`);
  }

  unmarkOne(key) {
    const element = this.overlays.get(key);
    if (!element) return;
    this.viewer.removeOverlay(element);
    this.overlays.delete(key);
  }

  // Centres (u, v) in view; zoomed so that about `spanMm` of the colon is visible.
  goTo(u, v, spanMm) {
    const viewport = this.viewer.viewport;
    viewport.panTo(this.viewportPoint(u, v));
    if (spanMm) {
      const a = this.viewportPoint(u, v - spanMm / 2), b = this.viewportPoint(u, v + spanMm / 2);
      const width = Math.hypot(b.x - a.x, b.y - a.y);
      viewport.zoomTo(viewport.getHomeZoom() * (viewport.getHomeBounds().width / width));
    }
  }

  // Pans by a fraction of the visible width along the colon (positive: towards the cecum) and
  // of the visible height around it.
  panBy(alongFraction, aroundFraction = 0) {
    const viewport = this.viewer.viewport;
    const bounds = viewport.getBoundsNoRotate();
    const element = viewport.getContainerSize();
    const pixels = new OpenSeadragon.Point(alongFraction * element.x, aroundFraction * element.y);
    viewport.panBy(viewport.deltaPointsFromPixels(pixels));
    return bounds;
  }

  zoomBy(factor) {
    this.viewer.viewport.zoomBy(factor);
  }

  home() {
    this.viewer.viewport.goHome();
  }

  // Rectangle v (mm) ↔ centerline arc length (mm), through the server's ruler bands.
  arclengthAt(v) {
    return interpolate(this.ruler.v_mm, this.ruler.arclength_mm, v);
  }

  vAtArclength(s) {
    return interpolate(this.ruler.arclength_mm, this.ruler.v_mm, s);
  }

  wallScaleAt(v) {
    return interpolate(this.ruler.v_mm, this.ruler.wall_mm_per_flat_mm, v);
  }

  // The v (mm) at the centre of the view.
  centerV() {
    const centre = this.viewer.viewport.getCenter(true);
    const image = this.viewer.viewport.viewportToImageCoordinates(centre);
    return Math.min(Math.max(image.y * this.mmPerPixel(), 0), this.ruler.height_mm);
  }

  drawRuler() {
    if (!this.ruler || !this.viewer.world.getItemCount()) return;
    const canvas = this.rulerCanvas;
    const width = canvas.clientWidth;
    canvas.width = width * devicePixelRatio;
    canvas.height = canvas.clientHeight * devicePixelRatio;
    const g = canvas.getContext('2d');
    g.scale(devicePixelRatio, devicePixelRatio);
    g.clearRect(0, 0, width, canvas.clientHeight);
    const total = this.ruler.arclength_mm[this.ruler.arclength_mm.length - 1];
    const first = this.ruler.arclength_mm[0];
    const pxPerMm = Math.abs(this.elementX(this.vAtArclength(total)) -
                             this.elementX(this.vAtArclength(first))) / Math.max(total - first, 1);
    const step = NICE_MM.find((mm) => mm * pxPerMm >= 12) || 1000;  // tick spacing, mm
    g.font = '11px system-ui, sans-serif';
    g.fillStyle = '#d7dde4';
    g.strokeStyle = '#8b96a3';
    g.textAlign = 'center';
    // The map's scale varies along the colon, so ticks bunch where it is shrunk: every tick is
    // drawn, a label only where it has room.
    let lastLabel = -Infinity;
    // Labels count from the rectum end of the whole colon, so they run on across segments.
    const offset = this.colonAt(0) - this.arclengthAt(0);
    for (let s = Math.ceil(first / step) * step; s <= total; s += step) {
      const x = this.elementX(this.vAtArclength(s));
      if (x < -40 || x > width + 40) continue;
      const label = `${((s + offset) / 10).toFixed(step < 10 ? 1 : 0)} cm`;
      const room = Math.abs(x - lastLabel) > g.measureText(label).width + 14;
      g.beginPath();
      g.moveTo(x, 0);
      g.lineTo(x, room ? 8 : 4);
      g.stroke();
      if (!room) continue;
      g.fillText(label, x, 20);
      lastLabel = x;
    }
    const segments = this.layout ? this.layout.segments : [];
    const isFirst = !segments.length || segments[0].id === this.segment;
    const isLast = !segments.length || segments[segments.length - 1].id === this.segment;
    this.drawEndLabel(g, isFirst ? 'rectum' : `segment ${this.segment} starts`, this.elementX(0), width, 'left');
    this.drawEndLabel(g, isLast ? 'cecum' : `segment ${this.segment} ends`,
                      this.elementX(this.ruler.height_mm), width, 'right');
    this.drawScaleBar();
  }

  drawEndLabel(g, text, x, width, side) {
    if (x < -10 || x > width + 10) return;
    g.fillStyle = '#ffb347';
    g.textAlign = side === 'left' ? 'left' : 'right';
    g.fillText(text, side === 'left' ? x + 3 : x - 3, 31);
    g.fillStyle = '#d7dde4';
    g.textAlign = 'center';
  }

  // The bar is a round number of wall mm at the centre of the view.
  drawScaleBar() {
    const v = this.centerV();
    const flatMmPerPx = 1 / (Math.abs(this.elementX(v + 1) - this.elementX(v)) || 1);
    const wallMmPerPx = flatMmPerPx * this.wallScaleAt(v);
    const mm = NICE_MM.find((n) => n / wallMmPerPx >= 60) || 1000;
    const bar = this.scaleElement.querySelector('.bar-line');
    bar.style.width = `${Math.round(mm / wallMmPerPx)}px`;
    this.scaleElement.querySelector('span').textContent =
      `${mm >= 10 ? `${mm / 10} cm` : `${mm} mm`} of wall here · map scale ${this.wallScaleAt(v).toFixed(2)}`;
    this.scaleElement.dataset.wallMmPerPx = wallMmPerPx.toFixed(4);
  }
}

// Piecewise-linear y(x) through sorted xs (clamped at the ends).
export function interpolate(xs, ys, x) {
  const n = xs.length;
  if (x <= xs[0]) return ys[0];
  if (x >= xs[n - 1]) return ys[n - 1];
  let lo = 0, hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] <= x) lo = mid;
    else hi = mid;
  }
  const t = xs[hi] === xs[lo] ? 0 : (x - xs[lo]) / (xs[hi] - xs[lo]);
  return ys[lo] + t * (ys[hi] - ys[lo]);
}
