// Colours of the 3-D view, shared with the end-to-end pixel check.
export const PALETTE = {
  background: 0x15191e,
  grid: 0x3a424c,
  gridCentre: 0x56606c,
  plate: 0x434d4a, // neutral: blue and red are the muscles'
  plateEdge: 0xa3b3ad,
  bone: 0xe8d8b0, // skeleton shapes
  joint: 0xf29b38, // joint centres
  point: 0xffe14d, // measured, labeled points
  ghost: 0x9aa3ad, // measured points without a label (ghosts, unlabeled)
  marker: 0x2ad4ff, // estimated markers of the model
  grf: 0x38d97a, // ground-reaction arrows (measured by a plate)
  grfEstimated: 0x2ad4ff, // the EKF-D's estimated reactions (beside the plates): the estimate's cyan, translucent
} as const;
