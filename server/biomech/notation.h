// Notation used throughout server/biomech (write it once, keep to it).
//
// Points and frames: W world (lab), B a body, P its parent, J a joint, M a marker, O a body's
// origin (its proximal joint centre), G a body's centre of mass (the papers' centre of gravity),
// A a clinical (anatomical) segment frame fixed in its body (clinical.h).
//   p_WB    position of body B's origin O in W, expressed in W (p_WBo, written p_WB).
//   p_BM    position of marker M in B's frame (body-fixed, constant once scaled).
//   p_PJ    position of joint J (= the child's origin) in the parent's frame.
//   p_BG    position of B's centre of mass in B's frame; I_BG its inertia about G, B's axes
//           (I_W: the same in world axes). A `_ref` suffix: the unscaled model's value.
//   p_B, p_W  a point of a path or a joint centre in a body's frame, in the world.
//   R_WB    rotation taking vectors expressed in B to W (the papers' A_b); R_BA a clinical
//           frame's axes in its body, R_WA = R_WB R_BA.
//   w_WB    angular velocity of B in W, expressed in W;  w_WB_B (or w_B) the same in B's axes.
//   v_WBo   velocity of B's origin in W, expressed in W;  a_WBo its acceleration.
//   alpha_WB  angular acceleration of B in W, expressed in W;  a_G of the centre of mass.
//   e_W(j)  world axis of rotational coordinate j (translations: the unit axis).
// Forces and moments, world axes unless a frame follows: f_W a force; n_WG a moment about G,
// n_WO about a body's origin (OriginWrench), f_WJ and n_WJ the joint's force and moment on the
// child (about its origin). Ground reactions are external wrenches on the feet.
//
// Generalized coordinates z (2023 paper §2.1, 2025 paper Eq. 7): bodies in the model's order
// (parents before children), each body's coordinates contiguous:
//   FREE       [x y z α β γ]  origin in W, then absolute angles
//   SPHERICAL  [α β γ]        absolute angles:  R_WB = Rz(γ) Ry(β) Rx(α)
//   UNIVERSAL  [q0 q1]        relative:         R_WB = R_WP Rot(a0, q0) Rot(a1, q1)
//   REVOLUTE   [q0]           relative:         R_WB = R_WP Rot(a0, q0)
// For the default model that is 52 coordinates: pelvis 0–5, trunk 6–8, neck 9–10, head 11–13,
// arms/forearms/hands right 14–22 and left 23–31, right leg 32–41 (toes 41), left leg 42–51.
// The efforts T (inverse_dynamics.h) are laid out like z. Indices are typed in the Model
// (BodyIndex, MarkerIndex, DofIndex; model.h).
// The observation m = h(z) stacks the 3 coordinates of every marker of the protocol in order:
// m[3i..3i+2] = p_WM_i.  Scale factors k (Table 2) are 0-based in code, 1-based in model files.
//
// Sizes: n_z coordinates, n_T efforts, n_r measured efforts (the plates' components, T's last),
// n_m markers, n_k scale factors, n_F muscles, n_a actuated efforts (those the muscles supply).
#pragma once
