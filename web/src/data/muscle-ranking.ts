// The muscles to name first: the most active of a frame, and a muscle's force from its
// activation (force = activation × maximum isometric force, the model's muscles being
// activation-driven). Pure (unit-tested).

/**
 * Indices of the `n` largest finite activations, largest first (ties: the lower index first),
 * written into out (length ≥ n); returns how many were written.
 */
export function topActive(activations: ArrayLike<number>, n: number, out: Int32Array): number {
  let count = 0;
  for (let i = 0; i < activations.length; i++) {
    const a = activations[i];
    if (!Number.isFinite(a)) continue;
    // Insertion into the sorted prefix out[0..count).
    let k = count < n ? count : n - 1;
    if (count >= n && !(a > activations[out[n - 1]])) continue;
    while (k > 0 && a > activations[out[k - 1]]) {
      out[k] = out[k - 1];
      k--;
    }
    out[k] = i;
    if (count < n) count++;
  }
  return count;
}

/** A muscle's force (N) from its activation (0–1) and maximum isometric force; NaN when either is missing. */
export function muscleForce(activation: number, maxIsometricForce: number): number {
  return Number.isFinite(activation) && maxIsometricForce > 0 ? activation * maxIsometricForce : NaN;
}
