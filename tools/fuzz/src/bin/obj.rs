//! AFL++ target: obj bytes through load, bake, write, strip and inspect.

fn main() {
    afl::fuzz!(|data: &[u8]| celhull_fuzz::run(celhull_fuzz::Format::Obj, data));
}
