//! Prints the inverse kinematics of a robot file at its home pose.
fn main() {
    let path = std::env::args().nth(1).expect("usage: ik ROBOT.toml");
    match sheave_model::Robot::load(&path) {
        Ok(r) => {
            println!("{} ({}), {} cables", r.name(), r.class(), r.cable_count());
            for (c, s) in r
                .cables()
                .iter()
                .zip(r.inverse_kinematics(r.home()).unwrap())
            {
                println!(
                    "cable {}: l = {:.4} m, sigma = {:?}, beta = {:.4}",
                    c.index, s.length, s.swivel_angle, s.wrap_angle
                );
            }
        }
        Err(e) => println!("{e}"),
    }
}
