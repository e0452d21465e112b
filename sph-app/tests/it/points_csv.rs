//! CSV point files: columns by header or by position; bad lines are located.

use sph_app::points::read_csv;

fn file(name: &str, text: &str) -> String {
    let path = std::env::temp_dir().join(format!("sph-points-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn points_are_read_by_header_or_position() {
    let f = file("h.csv", "# a comment\nid,y,x,T\n1,0.5,0.25,300\n2,0.75,0.5,300\n");
    assert_eq!(read_csv(&f, 2).unwrap(), vec![vec![0.25, 0.5], vec![0.5, 0.75]]);
    let f = file("n.csv", "0.1,0.2,0.3\n\n0.4,0.5,0.6\n");
    assert_eq!(read_csv(&f, 3).unwrap(), vec![vec![0.1, 0.2, 0.3], vec![0.4, 0.5, 0.6]]);
}

#[test]
fn bad_point_files_name_the_line() {
    let f = file("bad.csv", "x,y\n0.1,0.2\n0.3,oops\n");
    let e = read_csv(&f, 2).unwrap_err();
    assert!(e.ends_with(":3: `oops` is not a number"), "{e}");
    let f = file("short.csv", "0.1\n");
    assert!(read_csv(&f, 2).unwrap_err().contains(":1: needs at least 2 columns"));
    let f = file("hdr.csv", "a,b\n1,2\n");
    assert!(read_csv(&f, 2).unwrap_err().contains("must name the columns x, y"));
    assert!(read_csv("/nonexistent/points.csv", 2).is_err());
}
