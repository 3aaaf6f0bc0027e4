//! OpenCV calibrations: `cv::FileStorage` YAML (`%YAML:1.0`, `!!opencv-matrix` with `rows`,
//! `cols`, `data`) and XML (`<opencv_storage>`), and ROS `camera_info` YAML. The camera matrix
//! is `camera_matrix`, `K` or `cameraMatrix`; the distortion `distortion_coefficients`, `D`,
//! `dist_coeffs` or `distCoeffs`; the size `image_width` and `image_height`; each in any case
//! (OpenCV's calibration tutorial writes `Camera_Matrix`, `Distortion_Coefficients` and
//! `image_Width`). A
//! `distortion_model` of `plumb_bob` or `rational_polynomial` (ROS) means the pinhole model,
//! `equidistant` or `fisheye` OpenCV's fisheye model; otherwise 5, 8 or 12 coefficients are the
//! pinhole model and 4 need `--model`.

use crate::Result;
use yaml_rust2::Yaml;

use super::{
    Calibration, image_size, intrinsics_of_matrix, opencv_fisheye, opencv_pinhole, yaml_number,
    yaml_numbers, yaml_text,
};
use crate::models::ModelKind;

const MATRIX_KEYS: [&str; 3] = ["camera_matrix", "K", "cameraMatrix"];
const DISTORTION_KEYS: [&str; 4] = ["distortion_coefficients", "D", "dist_coeffs", "distCoeffs"];

/// What either format gives: the values of the matrix and the distortion, the size, the
/// named model.
struct Found {
    matrix_key: String,
    matrix: Vec<f64>,
    distortion_key: String,
    distortion: Vec<f64>,
    size: Option<(u32, u32)>,
    model_name: Option<String>,
}

/// The entry of `doc`, a mapping, whose key is `name` in any case; `Yaml::BadValue` if none.
fn entry<'a>(doc: &'a Yaml, name: &str) -> (&'a Yaml, String) {
    doc.as_hash()
        .and_then(|h| {
            h.iter()
                .find(|(k, _)| k.as_str().is_some_and(|k| k.eq_ignore_ascii_case(name)))
                .map(|(k, v)| (v, k.as_str().unwrap_or(name).to_owned()))
        })
        .unwrap_or((&Yaml::BadValue, name.to_owned()))
}

pub fn read_yaml(doc: &Yaml, model: Option<ModelKind>) -> Result<Calibration> {
    let find = |keys: &[&'static str]| {
        keys.iter()
            .map(|k| entry(doc, k))
            .find(|(v, _)| !v.is_badvalue())
    };
    let (matrix, matrix_key) = find(&MATRIX_KEYS).ok_or_else(|| {
        fail!(
            "no camera matrix: expected one of {}",
            MATRIX_KEYS.join(", ")
        )
    })?;
    let (distortion, distortion_key) = find(&DISTORTION_KEYS).ok_or_else(|| {
        fail!(
            "no distortion coefficients: expected one of {}",
            DISTORTION_KEYS.join(", ")
        )
    })?;
    let size = match (entry(doc, "image_width").0, entry(doc, "image_height").0) {
        (Yaml::BadValue, Yaml::BadValue) => None,
        (w, h) => {
            let n = |y: &Yaml, k: &str| {
                yaml_number(y).ok_or_else(|| fail!("{k}: '{}' is not a number", yaml_text(y)))
            };
            Some(image_size(
                n(w, "image_width")?,
                n(h, "image_height")?,
                "image_width/height",
            )?)
        }
    };
    let model_name = entry(doc, "distortion_model").0.as_str().map(str::to_owned);
    let found = Found {
        matrix: yaml_matrix(matrix, &matrix_key)?,
        matrix_key,
        distortion: yaml_matrix(distortion, &distortion_key)?,
        distortion_key,
        size,
        model_name,
    };
    calibration(found, model, "OpenCV YAML")
}

/// A matrix written as `{rows, cols, data}` (FileStorage, ROS), a flat list or a list of rows.
fn yaml_matrix(y: &Yaml, key: &str) -> Result<Vec<f64>> {
    if y.as_hash().is_some() {
        let data = yaml_numbers(&y["data"], &format!("{key}.data"))?;
        if let (Some(rows), Some(cols)) = (yaml_number(&y["rows"]), yaml_number(&y["cols"]))
            && rows * cols != data.len() as f64
        {
            bail!(
                "{key}: {rows}x{cols} matrix with {} values in data",
                data.len()
            );
        }
        return Ok(data);
    }
    match y.as_vec() {
        Some(rows) if rows.iter().all(|r| r.as_vec().is_some()) => {
            let mut all = Vec::new();
            for r in rows {
                all.extend(yaml_numbers(r, key)?);
            }
            Ok(all)
        }
        _ => yaml_numbers(y, key),
    }
}

pub fn read_xml(text: &str, model: Option<ModelKind>) -> Result<Calibration> {
    let doc = roxmltree::Document::parse(text).map_err(|e| fail!("not valid XML: {e}"))?;
    let root = doc.root_element();
    if root.tag_name().name() != "opencv_storage" {
        bail!(
            "the root element is <{}>, not <opencv_storage>: not an OpenCV file",
            root.tag_name().name()
        );
    }
    let xml = Storage { doc: &doc, root };
    let matrix_key = MATRIX_KEYS
        .iter()
        .find(|k| xml.child(k).is_some())
        .ok_or_else(|| {
            fail!(
                "no camera matrix: expected one of <{}>",
                MATRIX_KEYS.join(">, <")
            )
        })?;
    let distortion_key = DISTORTION_KEYS
        .iter()
        .find(|k| xml.child(k).is_some())
        .ok_or_else(|| {
            fail!(
                "no distortion coefficients: expected one of <{}>",
                DISTORTION_KEYS.join(">, <")
            )
        })?;
    let size = xml.size()?;
    let found = Found {
        matrix_key: matrix_key.to_string(),
        matrix: xml.matrix(matrix_key)?,
        distortion_key: distortion_key.to_string(),
        distortion: xml.matrix(distortion_key)?,
        size,
        model_name: xml
            .child("distortion_model")
            .and_then(|n| n.text())
            .map(|t| t.trim().to_owned()),
    };
    calibration(found, model, "OpenCV XML")
}

/// An OpenCV `FileStorage` XML document, read element by element with the lines of errors.
struct Storage<'a, 'input> {
    doc: &'a roxmltree::Document<'input>,
    root: roxmltree::Node<'a, 'input>,
}

impl<'a, 'input> Storage<'a, 'input> {
    /// The root's element `name`, in any case.
    fn child(&self, name: &str) -> Option<roxmltree::Node<'a, 'input>> {
        self.root
            .children()
            .find(|n| n.is_element() && n.tag_name().name().eq_ignore_ascii_case(name))
    }

    fn line_of(&self, n: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }

    /// The numbers of an element's text; a bad one is reported at its own line.
    fn numbers(&self, n: roxmltree::Node, key: &str) -> Result<Vec<f64>> {
        let Some(text_node) = n.first_child().filter(|c| c.is_text()) else {
            return Ok(Vec::new());
        };
        let text = text_node.text().unwrap_or("");
        let start = text_node.range().start;
        let mut values = Vec::new();
        let mut rest = text;
        while let Some(at) = rest.find(|c: char| !c.is_whitespace()) {
            let token_start = text.len() - rest.len() + at;
            let token = rest[at..].split(char::is_whitespace).next().unwrap_or("");
            let value = token.parse::<f64>().ok().filter(|x| x.is_finite());
            let Some(value) = value else {
                bail!(
                    "line {}: {key}: '{token}' is not a number",
                    self.doc.text_pos_at(start + token_start).row
                );
            };
            values.push(value);
            rest = &rest[at + token.len()..];
        }
        Ok(values)
    }

    /// The values of the top-level matrix `key` (an element found before): its `<data>`,
    /// checked against its `<rows>` and `<cols>`, or its own text.
    fn matrix(&self, key: &str) -> Result<Vec<f64>> {
        let node = self.child(key).expect("found above");
        let element = |name: &str| {
            node.children()
                .find(|n| n.is_element() && n.tag_name().name() == name)
        };
        let Some(data) = element("data") else {
            return self.numbers(node, key);
        };
        let values = self.numbers(data, key)?;
        let dim = |name: &str| {
            element(name)
                .and_then(|n| n.text())
                .and_then(|t| t.trim().parse::<usize>().ok())
        };
        if let (Some(r), Some(c)) = (dim("rows"), dim("cols"))
            && r * c != values.len()
        {
            bail!(
                "line {}: {key}: {r}x{c} matrix with {} values",
                self.line_of(node),
                values.len()
            );
        }
        Ok(values)
    }

    /// `image_width` and `image_height`, both or neither.
    fn size(&self) -> Result<Option<(u32, u32)>> {
        let one = |n: roxmltree::Node, k: &str| -> Result<f64> {
            match self.numbers(n, k)?[..] {
                [v] => Ok(v),
                _ => bail!("line {}: {k}: expected one number", self.line_of(n)),
            }
        };
        match (self.child("image_width"), self.child("image_height")) {
            (Some(w), Some(h)) => Ok(Some(image_size(
                one(w, "image_width")?,
                one(h, "image_height")?,
                "image_width/height",
            )?)),
            (None, None) => Ok(None),
            _ => bail!("only one of image_width and image_height"),
        }
    }
}

fn calibration(found: Found, model: Option<ModelKind>, format: &str) -> Result<Calibration> {
    let intrinsics = intrinsics_of_matrix(&found.matrix, &found.matrix_key)?;
    let d = &found.distortion;
    let named = match found.model_name.as_deref() {
        None => None,
        Some("plumb_bob" | "rational_polynomial" | "radtan" | "pinhole") => Some(ModelKind::Opencv),
        Some("equidistant" | "fisheye" | "kannala_brandt") => Some(ModelKind::KannalaBrandt),
        Some(other) => bail!(
            "distortion_model '{other}' is not supported (plumb_bob, rational_polynomial, \
             equidistant, fisheye are)"
        ),
    };
    let chosen = match (named, model) {
        (Some(n), Some(m)) if n != m => bail!(
            "--model {}: the file says distortion_model {}",
            m.name(),
            found.model_name.as_deref().unwrap_or_default()
        ),
        (Some(n), _) => n,
        (None, Some(m)) => m,
        (None, None) if d.len() == 4 => bail!(
            "{}: 4 coefficients are either OpenCV's fisheye model (k1..k4) or its pinhole model \
             (k1, k2, p1, p2): say --model kannala-brandt or --model opencv",
            found.distortion_key
        ),
        (None, None) => ModelKind::Opencv,
    };
    let model = match chosen {
        ModelKind::KannalaBrandt => opencv_fisheye(intrinsics, d, &found.distortion_key)?,
        ModelKind::Opencv => opencv_pinhole(intrinsics, d, &found.distortion_key)?,
        other => bail!(
            "--model {}: an OpenCV file holds kannala-brandt or opencv",
            other.name()
        ),
    };
    Ok(Calibration {
        model,
        image_size: found.size,
        description: format!(
            "{format}, {}",
            if chosen == ModelKind::KannalaBrandt {
                "fisheye model"
            } else {
                "pinhole model"
            }
        ),
    })
}
