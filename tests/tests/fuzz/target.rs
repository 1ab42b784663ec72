//! The fuzz targets, their dictionaries and what one input does.

use crate::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Target {
    Obj,
    Off,
    Ply,
    Gltf,
    ConesJson,
    ConesThHat,
    ConesSings,
    ConesRawfield,
    Artifact,
    Soup,
}

pub(crate) const TARGETS: [Target; 10] = [
    Target::Obj,
    Target::Off,
    Target::Ply,
    Target::Gltf,
    Target::ConesJson,
    Target::ConesThHat,
    Target::ConesSings,
    Target::ConesRawfield,
    Target::Artifact,
    Target::Soup,
];

impl Target {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Target::Obj => "obj",
            Target::Off => "off",
            Target::Ply => "ply",
            Target::Gltf => "gltf",
            Target::ConesJson => "cones-json",
            Target::ConesThHat => "cones-th-hat",
            Target::ConesSings => "cones-sings",
            Target::ConesRawfield => "cones-rawfield",
            Target::Artifact => "artifact",
            Target::Soup => "soup",
        }
    }

    pub(crate) fn from_name(s: &str) -> Option<Target> {
        TARGETS.iter().copied().find(|t| t.name() == s.trim())
    }

    pub(crate) fn cone_source(self) -> Option<ConeSource> {
        Some(match self {
            Target::ConesJson => ConeSource::Json,
            Target::ConesThHat => ConeSource::ThHat,
            Target::ConesSings => ConeSource::Sings,
            Target::ConesRawfield => ConeSource::Rawfield,
            _ => return None,
        })
    }

    /// Committed fixtures used as seeds: (folder, extension or "" for all files).
    pub(crate) fn fixture_seeds(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Target::Obj => &[("fixtures/meshes", "obj"), ("fixtures/meshes/dirty", "")],
            Target::Off => &[("fixtures/meshes", "off")],
            Target::Ply => &[("fixtures/meshes", "ply")],
            Target::ConesJson => &[("fixtures/cones", "json")],
            Target::Artifact => &[("fixtures/artifacts/v1", "art"), ("fixtures/artifacts/v2", "art")],
            _ => &[],
        }
    }

    pub(crate) fn is_text(self) -> bool {
        !matches!(self, Target::Artifact | Target::Soup)
    }

    /// Tokens worth inserting (keywords, headers, typical lines).
    pub(crate) fn dictionary(self) -> &'static [&'static str] {
        match self {
            Target::Obj => &[
                "v ",
                "f ",
                "vt ",
                "vn ",
                "\\\n",
                "\\",
                "#",
                "/",
                "//",
                " -1",
                " 0",
                "\r\n",
                "f 1 2 3\n",
                "v 0 0 0\n",
                "f -1 -2 -3\n",
                "f 1/1/1 2/2/2 3/3/3 4/4/4\n",
                "v 1e400 nan -inf\n",
                "o x\n",
            ],
            Target::Off => &[
                "OFF",
                "COFF",
                "NOFF",
                "STCNOFF",
                "4OFF",
                "nOFF",
                "CNOFF ",
                "BINARY",
                "#",
                "\n",
                "3 0 1 2\n",
                "0 0 0\n",
                "4 0 1 2 3\n",
                "OFF\n3 1 0\n",
            ],
            Target::Ply => &[
                "ply\n",
                "format ascii 1.0\n",
                "format binary_little_endian 1.0\n",
                "format binary_big_endian 1.0\n",
                "format ascii 2.0\n",
                "element vertex 3\n",
                "element face 1\n",
                "element vertex 4294967296\n",
                "property float x\n",
                "property list uchar int vertex_indices\n",
                "property list uint int vertex_index\n",
                "property list float int vertex_indices\n",
                "property list int list\n",
                "element tristrips 1\n",
                "end_header\n",
                "comment ",
                "char ",
                "uchar ",
                "short ",
                "ushort ",
                "int ",
                "uint ",
                "float ",
                "double ",
                "int8 ",
                "uint16 ",
                "float64 ",
                "list ",
            ],
            Target::Gltf => &[
                "\"bufferView\":0,",
                "\"byteOffset\":4,",
                "\"byteStride\":4,",
                "\"count\":",
                "\"mode\":5,",
                "\"indices\":0,",
                "\"sparse\":{}",
                "5120",
                "5121",
                "5122",
                "5123",
                "5125",
                "5126",
                "\"VEC3\"",
                "\"SCALAR\"",
                "\"MAT4\"",
                "\"POSITION\"",
                "data:application/octet-stream;base64,",
                "glTF",
                "JSON",
                "BIN\0",
                "\"children\":[0],",
                "\"matrix\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0],",
                "null",
                "\"scene\":1,",
            ],
            Target::ConesJson => &[
                "\"format\"",
                "\"incflat-cones\"",
                "\"version\"",
                "\"cones\"",
                "\"mesh\"",
                "\"n_vertices\"",
                "[0, 1]",
                "[-1, 4]",
                "[4294967296, 1]",
                "\"index_base\"",
                "\"input\"",
                "\"convention\"",
                "null",
                "{}",
                "[]",
                ",",
            ],
            Target::ConesThHat => &[
                "6.283185307179586\n",
                "3.141592653589793\n",
                "4.71238898038469\n",
                "7.853981633974483\n",
                "1.5707963267948966\n",
                "12.566370614359172\n",
                "0\n",
                "-1\n",
                "nan\n",
                "inf\n",
                "\n",
                "  \n",
                "1 2\n",
            ],
            Target::ConesSings => &[
                "4 8\n",
                "1 0\n",
                "0 1\n",
                "0 -1\n",
                "-1 1\n",
                "4294967296 1\n",
                "9223372036854775807 1\n",
                "0 9223372036854775807\n",
                "0 -9223372036854775808\n",
                "64 1\n",
                "0 4\n",
                "\n",
            ],
            Target::ConesRawfield => &[
                "4 192\n", "1 4\n", "64 1\n", "0 0 0 ", "1 0 0 ", "nan ", "1e308 ", "\n", "2 4\n", "1e-300 ",
            ],
            Target::Artifact => &[
                "IFLA",
                "MESH",
                "GEOM",
                "CAND",
                "CONE",
                "XFLD",
                "PARM",
                "\u{1}\0",
                "\0\0\0\0\0\0\0\0",
            ],
            // Triangles over the first vertices, either orientation.
            Target::Soup => &[
                "\u{0}\u{1}\u{2}",
                "\u{1}\u{0}\u{3}",
                "\u{0}\u{1}\u{4}",
                "\u{2}\u{1}\u{0}",
            ],
        }
    }
}

/// What an input did (panics are caught around [`exec`]).
#[derive(Debug)]
pub(crate) enum Outcome {
    /// Some reader or importer accepted it.
    Accepted,
    /// Every call returned an error.
    Rejected,
    /// A call returned something that breaks a documented guarantee.
    Violation(String),
}

pub(crate) fn exec(t: Target, input: &[u8], cones: &[ConeMesh]) -> Outcome {
    match t {
        Target::Obj => mesh_target(InputFormat::Obj, input),
        Target::Off => mesh_target(InputFormat::Off, input),
        Target::Ply => mesh_target(InputFormat::Ply, input),
        Target::Gltf => mesh_target(InputFormat::Gltf, input),
        Target::Artifact => artifact_target(input),
        Target::Soup => soup_target(input),
        _ => cones_target(t.cone_source().unwrap(), input, cones),
    }
}
