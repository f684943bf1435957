// Which muscle is under the pointer: the drawn segments projected to the screen (the viewer
// fills them), the nearest to the camera among those whose drawn width covers the pointer.
// Pure and three.js-free (unit-tested).

/** Floats per projected segment: x0, y0, x1, y1 (px), depth0, depth1 (NDC z), half width (px). */
export const PICK_STRIDE = 7;

/**
 * The segment under (x, y): among those within their half width + `slackPx` of the point, the
 * one nearest the camera at its closest point; −1 if none. Segments with an end outside the
 * depth range [−1, 1] (behind the camera or past the far plane) are skipped.
 */
export function pickSegment(screen: Float32Array, n: number, x: number, y: number, slackPx = 3): number {
  let best = -1;
  let bestDepth = Infinity;
  for (let k = 0; k < n; k++) {
    const o = PICK_STRIDE * k;
    const x0 = screen[o], y0 = screen[o + 1], x1 = screen[o + 2], y1 = screen[o + 3];
    const d0 = screen[o + 4], d1 = screen[o + 5];
    if (!(d0 >= -1 && d0 <= 1 && d1 >= -1 && d1 <= 1)) continue;
    const dx = x1 - x0, dy = y1 - y0;
    const len2 = dx * dx + dy * dy;
    let t = len2 > 0 ? ((x - x0) * dx + (y - y0) * dy) / len2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    const ex = x0 + t * dx - x, ey = y0 + t * dy - y;
    const reach = screen[o + 6] + slackPx;
    if (ex * ex + ey * ey > reach * reach) continue;
    const depth = d0 + t * (d1 - d0);
    if (depth < bestDepth) {
      bestDepth = depth;
      best = k;
    }
  }
  return best;
}
