// The flattened colon, every segment of it, as deep-zoom IIIF images in one OpenSeadragon world,
// laid out as the reader chooses (flat-layout.js): stacked rows that fill a landscape screen, or
// one strip. Rectum first, read left to right. Under every row a ruler of centimetres along the
// centerline of the whole colon; over the view a scale bar for the place in view (a conformal
// map's scale varies along the colon, so the bar follows the position as well as the zoom).
//
// Coordinates: each segment's server image has u (around, mm of the rectangle) along x and v
// (along the colon) along y; the viewer turns the world by 270° so that v runs left to right.
// Its columns span u ∈ [−band, W + band] (the ruler's image_u_mm): the wall repeats across the
// cut, so a finding on the cut is whole once; thin lines mark the true cut at u = 0 and u = W.
// A point of the colon is { segment, u, v }; world mm are v exactly along y and u scaled by the
// image's (tiny) rounding difference along x.
/* global OpenSeadragon */
import { authHeaders, getJson } from './api.js';
import { ROW_OVERLAP_MM, piecesAt, rowLayout, rowLengthFor, stripLayout } from './flat-layout.js';

const ROTATION = 270;
const NICE_MM = [1, 2, 5, 10, 20, 50, 100, 200, 500];
const FIT_MARGIN = 0.04;  // of the layout's length, left and right of it when fitted
const NAVIGATOR_MAX_PX = [420, 160];  // the minimap's largest width and height

export class FlatView {
  constructor(element, rulerCanvas, scaleElement) {
    this.element = element;
    this.rulerCanvas = rulerCanvas;
    this.scaleElement = scaleElement;
    this.viewer = null;
    this.mode = 'default';
    this.arrangement = null;  // 'rows' | 'strip'; null: chosen by the screen's shape at open
    this.colon = null;        // the study record's layout: every segment and gap, in order
    this.frames = new Map();  // segment id -> { info, ruler, mmPerPxV, mmPerPxU }
    this.plan = null;         // flat-layout.js pieces of the arrangement shown
    this.marks = new Map();   // key -> { point, className, elements }
    this.onClick = () => {};
    this.onViewChange = () => {};  // told the segment at the centre of the view after a move
  }

  // Shows every flattened segment of the study (each segment is its own IIIF image, `{id}-{k}`).
  async open(studyId, colon, mode = this.mode) {
    this.studyId = studyId;
    this.colon = colon;
    this.mode = mode;
    const ids = colon ? colon.segments.filter((s) => s.flattened).map((s) => s.id) : [1];
    const loaded = await Promise.all(ids.map((id) => Promise.all([
      getJson(`/iiif/3/${studyId}-${id}/info.json`),
      getJson(`/api/v1/studies/${studyId}/ruler?bands=2048&segment=${id}`),
    ])));
    this.frames = new Map(ids.map((id, k) => [id, makeFrame(...loaded[k])]));
    if (!this.viewer) this.createViewer();
    this.arrange(this.arrangement || this.defaultArrangement());
  }

  // Rows on a landscape view, the strip on a portrait one.
  defaultArrangement() {
    return this.element.clientWidth >= this.element.clientHeight ? 'rows' : 'strip';
  }

  setMode(mode) {
    if (mode === this.mode || !this.plan) return;
    this.mode = mode;
    this.arrange(this.arrangement, this.viewer.viewport.getBounds());
  }

  setArrangement(kind) {
    if (kind !== this.arrangement && this.plan) this.arrange(kind);
  }

  // Lays the segments out as `kind` and opens their pieces; keeps `bounds` in view if given (the
  // same pieces in another render mode), else fits the start of the colon to the screen.
  arrange(kind, bounds = null) {
    this.arrangement = kind;
    const segments = [...this.frames].map(([id, f]) => ({ id, widthMm: f.worldWidth,
                                                           heightMm: f.ruler.height_mm }));
    const aspect = this.element.clientWidth / Math.max(this.element.clientHeight, 1);
    this.plan = kind === 'rows' ? rowLayout(segments, rowLengthFor(segments, aspect))
                                : stripLayout(segments);
    this.viewer.setAjaxHeaders(authHeaders());
    this.fitNavigator();
    this.viewer.open(this.plan.pieces.map((p) => this.tiledImage(p)));
    this.viewer.addOnceHandler('open', () => {
      if (bounds) this.viewer.viewport.fitBounds(bounds, true);
      else this.home(true);
      for (const key of this.marks.keys()) this.placeMark(key);
      this.markCuts();
      this.drawRuler();
    });
  }

  // The minimap takes the layout's shape on screen (the turn lays world y across): a wide band
  // for the strip, a narrow column for the rows.
  fitNavigator() {
    const { x0, x1, y0, y1 } = this.plan.bounds;
    const scale = Math.min(NAVIGATOR_MAX_PX[0] / (y1 - y0), NAVIGATOR_MAX_PX[1] / (x1 - x0));
    this.viewer.navigator.setWidth(Math.round((y1 - y0) * scale));
    this.viewer.navigator.setHeight(Math.round((x1 - x0) * scale));
  }

  // One piece: the segment's image placed so that its rows v ∈ [v0, v1] land at the piece's
  // place, clipped to them (OpenSeadragon loads no tile outside the clip).
  tiledImage(piece) {
    const f = this.frames.get(piece.segment);
    const source = new OpenSeadragon.IIIFTileSource({ ...f.info, tileFormat: 'jpg',
                                                      tileQuality: this.mode });
    const top = piece.v0 / f.mmPerPxV, rows = (piece.v1 - piece.v0) / f.mmPerPxV;
    return { tileSource: source, x: piece.x, y: piece.y - piece.v0, width: f.worldWidth,
             clip: new OpenSeadragon.Rect(0, top, f.info.width, rows) };
  }

  createViewer() {
    this.viewer = OpenSeadragon({
      element: this.element,
      prefixUrl: 'vendor/openseadragon/images/',
      degrees: ROTATION,
      drawer: 'canvas',  // works on every client, GPU or not (headless Chromium has no WebGL)
      showNavigator: true,
      navigatorPosition: 'TOP_RIGHT',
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
      const point = this.pointAtPixel(event.position);
      if (point) this.onClick(point, event.originalEvent);
    });
    this.viewer.addHandler('update-viewport', () => this.drawRuler());
    this.viewer.addHandler('resize', () => this.drawRuler());
    this.viewer.addHandler('animation-finish', () => {
      const centre = this.pieceAtWorld(this.viewer.viewport.getCenter(true), true);
      if (centre) this.onViewChange(centre.piece.segment);
    });
  }

  frame(segment) {
    const f = this.frames.get(segment);
    if (!f) throw new Error(`segment ${segment} is not shown`);
    return f;
  }

  // The world point (mm) of a colon point drawn in `piece`.
  worldOf(piece, u, v) {
    const f = this.frames.get(piece.segment);
    return new OpenSeadragon.Point(piece.x + (u - f.ruler.image_u_mm[0]) * f.mmPerPxV / f.mmPerPxU,
                                   piece.y + v - piece.v0);
  }

  // The piece drawn at a world point and the colon point there; null off every piece, or with
  // `nearest` the piece closest to it.
  pieceAtWorld(world, nearest = false) {
    let best = null, bestDistance = Infinity;
    for (const piece of this.plan ? this.plan.pieces : []) {
      const f = this.frames.get(piece.segment);
      const dx = Math.max(piece.x - world.x, 0, world.x - piece.x - f.worldWidth);
      const dy = Math.max(piece.y - world.y, 0, world.y - piece.y - (piece.v1 - piece.v0));
      const distance = Math.hypot(dx, dy);
      if (distance < bestDistance) [best, bestDistance] = [piece, distance];
    }
    if (!best || (bestDistance > 0 && !nearest)) return null;
    const f = this.frames.get(best.segment);
    const v = Math.min(Math.max(best.v0 + world.y - best.y, best.v0), best.v1);
    const u = f.ruler.image_u_mm[0] + (world.x - best.x) * f.mmPerPxU / f.mmPerPxV;
    return { piece: best, point: { segment: best.segment, u, v } };
  }

  // The colon point at a pixel of the viewer element, or null off the images. In the overlap
  // band u is below 0 or above W: the server resolves it to the twin's wall point.
  pointAtPixel(pixel) {
    const hit = this.pieceAtWorld(this.viewer.viewport.pointFromPixel(pixel));
    return hit ? hit.point : null;
  }

  // The query naming a colon point, for the linked views.
  pointQuery({ segment, u, v }) {
    return `?segment=${segment}&u=${u.toFixed(3)}&v=${v.toFixed(3)}`;
  }

  // Centerline mm from the rectum end of the whole colon at a point.
  colonAt({ segment, v }) {
    const r = this.frame(segment).ruler;
    return interpolate(r.v_mm, r.colon_mm || r.arclength_mm, v);
  }

  wallScaleAt({ segment, v }) {
    const r = this.frame(segment).ruler;
    return interpolate(r.v_mm, r.wall_mm_per_flat_mm, v);
  }

  // The true cut, u = 0 and u = W, as thin lines along every piece (a rectangle 0.1 mm wide in
  // u — OpenSeadragon cannot turn one of no width; its bounding box on screen, turned with the
  // image, is a line styled by CSS).
  markCuts() {
    this.plan.pieces.forEach((piece) => {
      const width = this.frames.get(piece.segment).ruler.width_mm;
      for (const u of [0, width]) {
        const element = document.createElement('div');
        element.className = 'cut-line';
        element.dataset.segment = piece.segment;
        element.dataset.row = piece.row;
        element.title = 'the cut: the image repeats the wall beyond this line';
        const a = this.worldOf(piece, u, piece.v0), b = this.worldOf(piece, u + 0.1, piece.v1);
        this.viewer.addOverlay({ element, location: new OpenSeadragon.Rect(a.x, a.y, b.x - a.x, b.y - a.y),
                                 rotationMode: OpenSeadragon.OverlayRotationMode.BOUNDING_BOX });
      }
    });
  }

  // A marker (an element of `className`) at a colon point; the same key moves it. It shows in
  // every piece that draws the point (two where rows overlap) and twice near the cut (once in
  // the overlap band). With `radiusMm` (of the flattened image) it is a region: the element
  // covers the square of that half-width around the point (a circle by CSS), scaled with zoom.
  mark(key, point, className, radiusMm = 0) {
    this.marks.set(key, { point, className, radiusMm,
                          elements: this.marks.get(key)?.elements || [] });
    this.placeMark(key);
  }

  unmark(key) {
    const mark = this.marks.get(key);
    if (!mark) return;
    for (const element of mark.elements) this.viewer.removeOverlay(element);
    this.marks.delete(key);
  }

  placeMark(key) {
    const mark = this.marks.get(key);
    for (const element of mark.elements) this.viewer.removeOverlay(element);
    mark.elements = [];
    if (!this.plan || !this.frames.has(mark.point.segment)) return;
    const { segment, u, v } = mark.point;
    for (const piece of piecesAt(this.plan, segment, v)) {
      for (const at of [u, this.twinU(segment, u)].filter((x) => x !== null)) {
        const element = document.createElement('div');
        element.className = mark.className;
        element.dataset.key = key;
        element.dataset.segment = segment;
        this.viewer.addOverlay(mark.radiusMm
          ? { element, location: this.regionAround(piece, at, v, mark.radiusMm),
              rotationMode: OpenSeadragon.OverlayRotationMode.BOUNDING_BOX }
          : { element, location: this.worldOf(piece, at, v),
              placement: OpenSeadragon.Placement.CENTER });
        mark.elements.push(element);
      }
    }
  }

  // The world square of half-width `radiusMm` (flat mm) around a colon point drawn in `piece`.
  regionAround(piece, u, v, radiusMm) {
    const a = this.worldOf(piece, u - radiusMm, v - radiusMm);
    const b = this.worldOf(piece, u + radiusMm, v + radiusMm);
    return new OpenSeadragon.Rect(a.x, a.y, b.x - a.x, b.y - a.y);
  }

  // The other u at which the image shows the wall point at u, or null: u ± W inside image_u_mm.
  twinU(segment, u) {
    const r = this.frame(segment).ruler;
    const [lo, hi] = r.image_u_mm;
    const twin = [u + r.width_mm, u - r.width_mm].find((t) => t >= lo && t <= hi);
    return twin === undefined ? null : twin;
  }

  // Centres a colon point in view (its first piece); zoomed so that about `spanMm` of the colon
  // fills the view's width (world y is v, and the turn lays y across the screen).
  goTo(point, spanMm) {
    const [piece] = piecesAt(this.plan, point.segment, point.v);
    if (!piece) return;
    this.viewer.viewport.panTo(this.worldOf(piece, point.u, point.v));
    if (spanMm) this.viewer.viewport.zoomTo(1 / spanMm);
  }

  // The start of the colon fitted to the screen: the arrangement's length across the view's
  // width; centred if it is all in view, else its first rows at the top.
  home(immediately = false) {
    const viewport = this.viewer.viewport, { x0, x1, y0, y1 } = this.plan.bounds;
    const across = (y1 - y0) * (1 + 2 * FIT_MARGIN);
    const container = viewport.getContainerSize();
    const tall = across * container.y / container.x;  // world mm from the top of the view to the bottom
    const margin = (y1 - y0) * FIT_MARGIN;
    const centreX = x1 - x0 + 2 * margin <= tall ? (x0 + x1) / 2 : x1 + margin - tall / 2;
    viewport.zoomTo(1 / across, null, immediately);
    viewport.panTo(new OpenSeadragon.Point(centreX, (y0 + y1) / 2), immediately);
  }

  // Pans by a fraction of the visible width along the colon and of the visible height.
  panBy(alongFraction, aroundFraction = 0) {
    const viewport = this.viewer.viewport;
    const element = viewport.getContainerSize();
    const pixels = new OpenSeadragon.Point(alongFraction * element.x, aroundFraction * element.y);
    viewport.panBy(viewport.deltaPointsFromPixels(pixels));
  }

  // A page on: the next screen of rows, or along the strip.
  page(direction) {
    if (this.arrangement === 'rows') this.panBy(0, 0.9 * direction);
    else this.panBy(0.9 * direction);
  }

  zoomBy(factor) {
    this.viewer.viewport.zoomBy(factor);
  }

  // The segment and v at the centre of the view (the nearest piece's).
  centre() {
    return this.pieceAtWorld(this.viewer.viewport.getCenter(true), true);
  }

  // The screen pixel of a colon point drawn in `piece`.
  pixelOf(piece, u, v) {
    return this.viewer.viewport.pixelFromPoint(this.worldOf(piece, u, v), true);
  }

  drawRuler() {
    if (!this.plan || !this.viewer.world.getItemCount()) return;
    const canvas = this.rulerCanvas;
    const [width, height] = [canvas.clientWidth, canvas.clientHeight];
    canvas.width = width * devicePixelRatio;
    canvas.height = height * devicePixelRatio;
    const g = canvas.getContext('2d');
    g.scale(devicePixelRatio, devicePixelRatio);
    g.clearRect(0, 0, width, height);
    g.font = '11px system-ui, sans-serif';
    this.regionsInView = new Set();
    for (const piece of this.plan.pieces) this.drawPieceRuler(g, piece, width, height);
    canvas.setAttribute('aria-label', `ruler; colon regions in view: ${[...this.regionsInView].join(', ') || 'none named'}`);
    this.drawScaleBar();
  }

  // The ruler under one piece: ticks of centerline arclength, labelled in cm from the rectum end
  // of the whole colon (they run on across rows and segments); the piece's ends named.
  drawPieceRuler(g, piece, width, height) {
    const r = this.frames.get(piece.segment).ruler, u = r.image_u_mm[0];
    const start = this.pixelOf(piece, u, piece.v0), end = this.pixelOf(piece, u, piece.v1);
    if (end.x < -40 || start.x > width + 40 || start.y < -40 || start.y > height + 40) return;
    const xAt = (s) => this.pixelOf(piece, u, interpolate(r.arclength_mm, r.v_mm, s)).x;
    const [first, last] = [piece.v0, piece.v1].map((v) => interpolate(r.v_mm, r.arclength_mm, v));
    const pxPerMm = Math.abs(end.x - start.x) / Math.max(last - first, 1);
    const step = NICE_MM.find((mm) => mm * pxPerMm >= 12) || 1000;  // tick spacing, mm
    const offset = interpolate(r.v_mm, r.colon_mm || r.arclength_mm, 0) - r.arclength_mm[0];
    g.fillStyle = '#d7dde4';
    g.strokeStyle = '#8b96a3';
    g.textAlign = 'center';
    // The map's scale varies along the colon, so ticks bunch where it is shrunk: every tick is
    // drawn, a label only where it has room.
    let lastLabel = -Infinity;
    for (let s = Math.ceil(first / step) * step; s <= last; s += step) {
      const x = xAt(s);
      if (x < -40 || x > width + 40) continue;
      const label = `${((s + offset) / 10).toFixed(step < 10 ? 1 : 0)} cm`;
      const room = Math.abs(x - lastLabel) > g.measureText(label).width + 14;
      g.beginPath();
      g.moveTo(x, start.y);
      g.lineTo(x, start.y + (room ? 8 : 4));
      g.stroke();
      if (!room) continue;
      g.fillText(label, x, start.y + 20);
      lastLabel = x;
    }
    this.drawPieceEnds(g, piece, start, end);
    this.drawRegions(g, piece, start.y + 45);
  }

  // The colon's regions (rectum … cecum, from the server's anatomy) along a piece: a bracket
  // under each stretch with its name, so the reader always knows where on the colon a row is.
  drawRegions(g, piece, y) {
    const r = this.frames.get(piece.segment).ruler, u = r.image_u_mm[0];
    for (const region of r.anatomy || []) {
      const v0 = Math.max(region.v_start_mm, piece.v0), v1 = Math.min(region.v_end_mm, piece.v1);
      if (v1 <= v0) continue;
      const a = this.pixelOf(piece, u, v0).x, b = this.pixelOf(piece, u, v1).x;
      g.strokeStyle = '#5fd08a';
      g.beginPath();
      g.moveTo(a + 1, y - 4);
      g.lineTo(a + 1, y);
      g.lineTo(b - 1, y);
      g.lineTo(b - 1, y - 4);
      g.stroke();
      const name = region.name.replace('_', ' ');
      this.regionsInView.add(name);
      if (g.measureText(name).width + 8 > b - a) continue;
      g.fillStyle = '#5fd08a';
      g.textAlign = 'center';
      g.fillText(name, (a + b) / 2, y + 12);
    }
  }

  // Names the ends of a piece: the rectum, the cecum, where a segment starts and ends with the
  // gap after it, the reading order between rows and the stretch a row repeats from the last.
  drawPieceEnds(g, piece, start, end) {
    const segments = this.colon ? this.colon.segments : [{ id: piece.segment }];
    const k = segments.findIndex((s) => s.id === piece.segment);
    const r = this.frames.get(piece.segment).ruler;
    const label = (text, x, side, colour = '#ffb347') => {
      g.fillStyle = colour;
      g.textAlign = side;
      g.fillText(text, side === 'left' ? x + 3 : x - 3, start.y + 31);
    };
    if (piece.v0 === 0) label(k <= 0 ? 'rectum' : `segment ${piece.segment} starts`, start.x, 'left');
    else if (this.arrangement === 'rows') {
      const repeated = this.pixelOf(piece, r.image_u_mm[0], piece.v0 + ROW_OVERLAP_MM).x;
      g.fillStyle = 'rgba(79, 179, 255, 0.35)';
      g.fillRect(start.x, start.y + 1, repeated - start.x, 3);
      label(`row ${piece.row + 1} · repeats the last ${ROW_OVERLAP_MM / 10} cm`, start.x, 'left', '#4fb3ff');
    }
    if (piece.v1 < r.height_mm) {
      label(`continues in row ${piece.row + 2} ↓`, end.x, 'right', '#4fb3ff');
    } else if (k === segments.length - 1 || k < 0) {
      label('cecum', end.x, 'right');
    } else {
      const gap = this.colon.gaps[k];
      label(`segment ${piece.segment} ends · ${gap ? gap.note : ''}`, end.x, 'right');
    }
  }

  // The bar is a round number of wall mm at the centre of the view.
  drawScaleBar() {
    const centre = this.centre();
    if (!centre) return;
    const viewport = this.viewer.viewport, at = viewport.getCenter(true);
    const step = viewport.pixelFromPoint(at.plus(new OpenSeadragon.Point(0, 1)), true)
      .distanceTo(viewport.pixelFromPoint(at, true));
    const scale = this.wallScaleAt(centre.point);
    const wallMmPerPx = scale / (step || 1);
    const mm = NICE_MM.find((n) => n / wallMmPerPx >= 60) || 1000;
    const bar = this.scaleElement.querySelector('.bar-line');
    bar.style.width = `${Math.round(mm / wallMmPerPx)}px`;
    this.scaleElement.querySelector('span').textContent =
      `${mm >= 10 ? `${mm / 10} cm` : `${mm} mm`} of wall here · map scale ${scale.toFixed(2)}`;
    this.scaleElement.dataset.wallMmPerPx = wallMmPerPx.toFixed(4);
  }
}

// A segment's image and ruler with the image's mm per pixel along v (rows) and u (columns): equal
// but for rounding. The world is in v mm, so the image is info.width · mmPerPxV wide in it.
function makeFrame(info, ruler) {
  const mmPerPxV = ruler.height_mm / info.height;
  const mmPerPxU = (ruler.image_u_mm[1] - ruler.image_u_mm[0]) / info.width;
  return { info, ruler, mmPerPxV, mmPerPxU, worldWidth: info.width * mmPerPxV };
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
