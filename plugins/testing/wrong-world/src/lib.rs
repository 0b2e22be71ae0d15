//! A component that implements a different world than cellhost:vision/vision-plugin.

wit_bindgen::generate!({ path: "wit", world: "impostor" });

struct Impostor;

impl Guest for Impostor {
    fn configure(model: String) -> u32 {
        model.len() as u32
    }
}

export!(Impostor);
