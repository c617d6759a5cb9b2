//! The "what am I looking at" overlay: the formula, the colours and the controls.

use egui::{RichText, Ui};

/// Contents of the help window.
pub fn contents(ui: &mut Ui) {
    ui.label(RichText::new("dx/dt = (1 + κ(x)) R(φ(x)) f(x)").monospace().size(16.0));
    ui.label(
        "f(x) is a stable flow into the attractor x*. Your strokes teach a Gaussian process the rotation \
         φ(x) and the speed change κ(x) that turn f into what you drew; far from your strokes φ = κ = 0, \
         so the original flow is untouched and the attractor stays stable.",
    );
    ui.separator();
    ui.label(RichText::new("Colours").strong());
    ui.label("- light lines: streamlines of the reshaped flow (arrows show direction)");
    ui.label("- copper: GP influence - how strongly the data reshapes the flow there");
    ui.label(
        "- blue / red (colour layer phi or kappa): clockwise / counter-clockwise rotation, slower / faster",
    );
    ui.label("- green: your raw stroke; magenta: samples the GP took; grey: samples it rejected");
    ui.label("- black with a white dot: a launched trajectory and where it is now");
    ui.label(
        "- purple / red / yellow / cyan cells (convergence layer): starts that never reach x* within a few \
         times the original flow's own time - caught in a cycle, stalled at rest, still moving, diverged. \
         M(x) has full rank, so x* stays the only equilibrium and is stable nearby; that does not make \
         every start reach it.",
    );
    ui.separator();
    ui.label(RichText::new("Controls").strong());
    ui.label("- left-drag: draw a correction (the field bends as you draw)");
    ui.label("- Launch mode or Shift+click: start a trajectory from the click");
    ui.label("- click a sample: select it (hover shows J1, J2 and why); Delete removes it");
    ui.label("- Ctrl+Z / Ctrl+Shift+Z: undo / redo a stroke");
    ui.label("- middle-drag or two fingers: pan; wheel or pinch: zoom");
    ui.separator();
    ui.label(RichText::new("3-D view (the \"3-D\" button)").strong());
    ui.label(
        "The seed's Fig. 1: a 3-D linear flow reshaped to follow an expanding spiral. Coloured trajectories \
         pass through the reshaped region, grey ones never do; the grey surface is where the GP's variance \
         is half its prior (inside it the flow may be altered), and the slice cuts it open toward you.",
    );
    ui.label(
        "- Orbit: drag turns the camera; right-drag, Shift+drag or two fingers pan; wheel or pinch zoom",
    );
    ui.label("- Draw: strokes on the drawing plane (facing the camera through x*, or x/y/z = const)");
    ui.label("- Launch: a click starts a trajectory on the plane; hover a sample for its J1 / J2");
}
