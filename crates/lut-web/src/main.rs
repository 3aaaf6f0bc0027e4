//! Entry points: a native window (`cargo run -p lut-web`) and the web page (wasm32).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 800.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native(
        "fisheye-lut",
        options,
        Box::new(|cc| Ok(Box::new(lut_web::LutApp::new(cc)))),
    )
}

#[cfg(target_arch = "wasm32")]
fn main() {
    use wasm_bindgen::JsCast as _;
    eframe::WebLogger::init(log::LevelFilter::Warn).ok();
    wasm_bindgen_futures::spawn_local(async {
        let document = web_sys::window()
            .and_then(|w| w.document())
            .expect("the page has a document");
        let canvas = document
            .get_element_by_id("lut_web_canvas")
            .expect("index.html has a canvas with id lut_web_canvas")
            .dyn_into::<web_sys::HtmlCanvasElement>()
            .expect("lut_web_canvas is a canvas");
        let result = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(|cc| Ok(Box::new(lut_web::LutApp::new(cc)))),
            )
            .await;
        if let Some(loading) = document.get_element_by_id("loading") {
            match result {
                Ok(()) => loading.remove(),
                Err(e) => loading.set_inner_html(&format!(
                    "<p>The app could not start: {e:?}. See the browser console.</p>"
                )),
            }
        }
    });
}
