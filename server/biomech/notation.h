// Notation used throughout server/biomech (write it once, keep to it).
//
// Frames: W world (lab), B a body, P its parent, J a joint, M a marker, Cm a centre of mass.
//   p_WB    position of body B's origin (its proximal joint centre) in W, expressed in W.
//   p_BM    position of marker M in B's frame (body-fixed, constant once scaled).
//   p_PJ    position of joint J (= the child's origin) in the parent's frame.
//   R_WB    rotation taking vectors expressed in B to W (the papers' A_b).
//   w_WB    angular velocity of B in W, expressed in W;  w_WB_B  the same expressed in B.
//   v_WBo   velocity of B's origin in W, expressed in W.
//   e_W(j)  world axis of rotational coordinate j (translations: the unit axis).
//
// Generalized coordinates z (2023 paper §2.1, 2025 paper Eq. 7): bodies in the model's order
// (parents before children), each body's coordinates contiguous:
//   FREE       [x y z α β γ]  origin in W, then absolute angles
//   SPHERICAL  [α β γ]        absolute angles:  R_WB = Rz(γ) Ry(β) Rx(α)
//   UNIVERSAL  [q0 q1]        relative:         R_WB = R_WP Rot(a0, q0) Rot(a1, q1)
//   REVOLUTE   [q0]           relative:         R_WB = R_WP Rot(a0, q0)
// For the default model that is 52 coordinates: pelvis 0–5, trunk 6–8, neck 9–10, head 11–13,
// arms/forearms/hands right 14–22 and left 23–31, right leg 32–41 (toes 41), left leg 42–51.
// The observation m = h(z) stacks the 3 coordinates of every marker of the protocol in order:
// m[3i..3i+2] = p_WM_i.  Scale factors k (Table 2) are 0-based in code, 1-based in model files.
#pragma once
