//! Native and web entry points of the gpmds app (each constructs [`gpmds_app::GpmdsApp`]).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let exit_after = match gpmds::interactive::exit_after::ExitAfter::from_env() {
        Ok(exit) => exit,
        Err(message) => {
            eprintln!("gpmds: {message}");
            std::process::exit(2);
        }
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("gpmds"),
        renderer: eframe::Renderer::Glow,
        ..Default::default()
    };
    eframe::run_native(
        "gpmds",
        options,
        Box::new(|cc| {
            gpmds_app::GpmdsApp::setup_context(&cc.egui_ctx);
            let bench = std::env::var("GPMDS_BENCH")
                .ok()
                .and_then(|v| gpmds::interactive::bench::BenchKind::from_name(&v));
            let app = gpmds_app::GpmdsApp::new().restore(cc.storage).with_bench(bench);
            Ok(Box::new(app.with_exit_after(exit_after)))
        }),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    gpmds_app::web::start();
}
