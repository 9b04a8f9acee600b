// The reading layouts' geometry (web/src/js/flat-layout.js), without a browser: every stretch of
// every segment is laid out, rows overlap by what they promise, a segment starts a row of its own.
//   node --test tests/web/flat-layout.test.mjs
import assert from 'node:assert/strict';
import { describe, it } from 'node:test';

import { ROW_MM_RANGE, ROW_OVERLAP_MM, STRIP_GAP_MM, piecesAt, rowLayout, rowLengthFor, stripLayout }
  from '../../web/src/js/flat-layout.js';

// The collapsed phantom's two segments (mm): a short one in the rectum, the rest of the colon.
const COLLAPSED = [{ id: 1, widthMm: 104.5, heightMm: 249.2 }, { id: 2, widthMm: 112.1, heightMm: 1014.7 }];

describe('the stacked-row layout', () => {
  const rowMm = 260;
  const layout = rowLayout(COLLAPSED, rowMm);

  it('shows every point of every segment in a row', () => {
    for (const s of COLLAPSED)
      for (let v = 0; v <= s.heightMm; v += 0.5)
        assert.ok(piecesAt(layout, s.id, v).length >= 1, `segment ${s.id}, v = ${v}`);
  });

  it('cuts rows no longer than asked, each next row repeating the overlap', () => {
    for (const [k, p] of layout.pieces.entries()) {
      assert.ok(p.v1 - p.v0 <= rowMm + 1e-9);
      const next = layout.pieces[k + 1];
      if (next && next.segment === p.segment) assert.ok(Math.abs(p.v1 - next.v0 - ROW_OVERLAP_MM) < 1e-9);
    }
  });

  it('starts each segment on a row of its own, rectum first, rows downwards', () => {
    const firsts = layout.pieces.filter((p) => p.v0 === 0).map((p) => [p.segment, p.row]);
    assert.deepEqual(firsts, [[1, 0], [2, 1]]);
    layout.pieces.forEach((p, k) => {
      assert.equal(p.row, k);
      if (k) assert.ok(p.x < layout.pieces[k - 1].x, 'each row lies below the one before');
      assert.equal(p.y, 0, 'every row starts at the left');
    });
  });

  it('leaves room between rows for the ruler', () => {
    const [a, b] = layout.pieces;
    assert.ok(a.x - b.x > COLLAPSED[1].widthMm * 1.1);
  });

  it('refuses a row no longer than its overlap', () => {
    assert.throws(() => rowLayout(COLLAPSED, ROW_OVERLAP_MM), /longer than its overlap/);
  });
});

describe('the row length for a screen', () => {
  it('stays within 20–30 cm and grows with a wider screen', () => {
    const lengths = [0.05, 0.3, 0.6, 1, 1.8, 4].map((aspect) => rowLengthFor(COLLAPSED, aspect));
    for (const mm of lengths) assert.ok(mm >= ROW_MM_RANGE[0] && mm <= ROW_MM_RANGE[1], `${mm}`);
    for (let k = 1; k < lengths.length; ++k) assert.ok(lengths[k] >= lengths[k - 1]);
    assert.equal(lengths[0], ROW_MM_RANGE[0]);
    assert.equal(lengths[5], ROW_MM_RANGE[1]);
  });

  it('shapes the page of rows like the screen where the limits allow', () => {
    const aspect = 0.3, mm = rowLengthFor(COLLAPSED, aspect);
    assert.ok(mm > ROW_MM_RANGE[0] && mm < ROW_MM_RANGE[1], `${mm}`);
    const total = COLLAPSED[0].heightMm + COLLAPSED[1].heightMm;
    const rows = total / (mm - ROW_OVERLAP_MM), pitch = COLLAPSED[1].widthMm * 1.2;
    assert.ok(Math.abs(mm / (rows * pitch) - aspect) < 1e-9, `${mm / (rows * pitch)}`);
  });
});

describe('the single strip', () => {
  const layout = stripLayout(COLLAPSED);

  it('lays every segment whole in one row, in order, with a gap between', () => {
    assert.equal(layout.pieces.length, 2);
    const [a, b] = layout.pieces;
    assert.deepEqual([a.v0, a.v1, b.v0, b.v1], [0, 249.2, 0, 1014.7]);
    assert.equal(b.y - (a.y + a.v1), STRIP_GAP_MM);
    assert.equal(layout.bounds.y1, 249.2 + STRIP_GAP_MM + 1014.7);
  });
});
