// Where each part of the flattened colon lies on the viewer's plane: the pure geometry of the two
// reading layouts, with no drawing in it.
//
// The plane is in mm before the viewer's 270° turn: x runs around the colon (u; on screen it
// points up) and y along it (v; on screen it points right). A layout is a list of pieces, each a
// stretch v ∈ [v0, v1] of one segment placed with its u = uLo edge at x and its v0 at y:
//   - 'strip': every segment whole, end to end in one row, a gap between segments;
//   - 'rows':  every segment cut into rows of rowMm (each next row repeats the last overlapMm of
//     the row before, so nothing at a row's end is read only at the edge of the screen), rows
//     stacked downwards, a segment always starting a new row: rectum at the top left, read like
//     a page.

export const STRIP_GAP_MM = 60;       // between consecutive segments in the strip
export const ROW_OVERLAP_MM = 30;     // repeated at the start of each next row
export const ROW_SPACING = 0.2;       // between rows, as a fraction of the widest row (for the ruler)
export const ROW_MM_RANGE = [200, 300];

// segments: [{ id, widthMm (the image's u extent, band included), heightMm (v length) }], rectum
// end first. Returns { kind, pieces: [{ segment, row, v0, v1, x, y }], bounds: { x0, x1, y0, y1 } }.
export function stripLayout(segments) {
  const pieces = [];
  let y = 0;
  for (const s of segments) {
    pieces.push({ segment: s.id, row: 0, v0: 0, v1: s.heightMm, x: 0, y });
    y += s.heightMm + STRIP_GAP_MM;
  }
  return withBounds('strip', pieces, segments);
}

export function rowLayout(segments, rowMm, overlapMm = ROW_OVERLAP_MM) {
  if (!(rowMm > overlapMm)) throw new Error(`a row (${rowMm} mm) must be longer than its overlap`);
  const pitch = rowPitch(segments);
  const pieces = [];
  let row = 0;
  for (const s of segments) {
    for (let v0 = 0; ; v0 += rowMm - overlapMm) {
      const v1 = Math.min(v0 + rowMm, s.heightMm);
      pieces.push({ segment: s.id, row, v0, v1, x: -row * pitch, y: 0 });
      ++row;
      if (v1 >= s.heightMm) break;
    }
  }
  return withBounds('rows', pieces, segments);
}

// The row length in [200, 300] mm whose page of rows is closest to the screen's shape
// (aspect = width / height): rows × pitch tall and rowMm wide.
export function rowLengthFor(segments, aspect) {
  const total = segments.reduce((sum, s) => sum + s.heightMm, 0);
  const pitch = rowPitch(segments);
  // rowMm / (rows · pitch) = aspect with rows ≈ total / (rowMm − overlap): solve for rowMm.
  const fit = (ROW_OVERLAP_MM + Math.sqrt(ROW_OVERLAP_MM ** 2 + 4 * aspect * total * pitch)) / 2;
  return Math.min(Math.max(fit, ROW_MM_RANGE[0]), ROW_MM_RANGE[1]);
}

// From one row's top to the next's: the widest segment and the room for its ruler.
function rowPitch(segments) {
  return Math.max(...segments.map((s) => s.widthMm)) * (1 + ROW_SPACING);
}

// The pieces that show v of segment id (two where consecutive rows overlap).
export function piecesAt(layout, id, v) {
  return layout.pieces.filter((p) => p.segment === id && v >= p.v0 && v <= p.v1);
}

function withBounds(kind, pieces, segments) {
  const width = new Map(segments.map((s) => [s.id, s.widthMm]));
  const bounds = { x0: Infinity, x1: -Infinity, y0: Infinity, y1: -Infinity };
  for (const p of pieces) {
    bounds.x0 = Math.min(bounds.x0, p.x);
    bounds.x1 = Math.max(bounds.x1, p.x + width.get(p.segment));
    bounds.y0 = Math.min(bounds.y0, p.y);
    bounds.y1 = Math.max(bounds.y1, p.y + p.v1 - p.v0);
  }
  return { kind, pieces, bounds };
}
