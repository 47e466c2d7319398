//! Cameras: which line through the grid each pixel sees (SPEC section 6).

use super::ProjectError;
use crate::grid::SphericalGrid;
use crate::ray::Ray;
use glam::DVec3;

/// How a camera's pixels see the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Lens {
    /// Parallel lines along the view, through an image plane of this world size
    /// (`None`: the grid's outer diameter, square).
    Orthographic { extent: Option<(f64, f64)> },
    /// Lines from the eye, `fov_y` radians between the image's top and bottom edges.
    Perspective { eye: DVec3, fov_y: f64 },
}

/// A camera: an orthographic projection (every pixel sees a parallel line through the
/// whole grid) or a pinhole one (every pixel sees a half-line from the eye).
///
/// Pixel `(row, col)` of a `PX x PY` image, row 0 at the top, looks along `+view`
/// through the point `look_at + (col + 0.5 - PX/2) * (W/PX) * right + (PY/2 - row - 0.5)
/// * (H/PY) * up'` of the image plane, with `right = normalize(view x up)` and
/// `up' = right x normalize(view)`. Orthographic lines count every point of the grid on
/// them; perspective ones start at the eye, their image plane at unit distance from it
/// and `H = 2 tan(fov_y / 2)`, `W = H * PX / PY` (square pixels).
///
/// Rays are unit vectors, so a visit's time and its world length are the same.
///
/// ```
/// use spherical_traversal::Camera;
/// use glam::DVec3;
///
/// // Oblique, 256 x 128 pixels, the image plane 4 x 2 world units wide.
/// let ortho = Camera::orthographic(DVec3::new(1.0, 1.0, -1.0))
///     .extent(4.0, 2.0)
///     .size(256, 128);
/// // A pinhole camera 10 units from the origin, 40 degrees from top to bottom.
/// let pinhole = Camera::perspective(DVec3::new(0.0, -10.0, 0.0), DVec3::ZERO)
///     .fov_y(40f64.to_radians());
/// assert_eq!(pinhole.pixels(), (512, 512));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    lens: Lens,
    view: DVec3,
    up: Option<DVec3>,
    look_at: Option<DVec3>,
    size: (usize, usize),
}

/// A camera from optional parts, as the command line and the bindings take them: with an
/// `eye`, a pinhole camera looking at `look_at` (the grid's centre if not given) with a
/// vertical field of view of `fov_y` radians; without one, an orthographic camera along
/// `view` (`+z` if not given) centred on `look_at`, `extent` wide and high. `up` and `size`
/// as [`Camera::up`] and [`Camera::size`]; `None` takes [`Camera`]'s defaults.
///
/// ```
/// use spherical_traversal::{CameraParts, Convention, Edges, SphericalGrid};
/// use glam::DVec3;
///
/// let grid = SphericalGrid::builder(Convention::Physics)
///     .radial(Edges::uniform(0.0, 1.0, 4))
///     .build()?;
/// let parts = CameraParts { eye: Some(DVec3::new(0.0, -5.0, 0.0)), ..CameraParts::default() };
/// assert_eq!(parts.camera(&grid)?.pixels(), (512, 512));
/// // An extent belongs to an orthographic camera.
/// let extent = CameraParts { extent: Some((2.0, 2.0)), ..parts };
/// assert!(extent.camera(&grid).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraParts {
    /// An orthographic camera's view direction.
    pub view: Option<DVec3>,
    /// A pinhole camera's eye: given, the camera is a pinhole camera.
    pub eye: Option<DVec3>,
    /// The point the camera looks at.
    pub look_at: Option<DVec3>,
    /// An orthographic image's world width and height.
    pub extent: Option<(f64, f64)>,
    /// A pinhole camera's vertical field of view, radians.
    pub fov_y: Option<f64>,
    /// The image's up direction.
    pub up: Option<DVec3>,
    /// The image size in pixels, `(PX, PY)`.
    pub size: Option<(usize, usize)>,
}

/// A part of [`CameraParts`] given to the kind of camera it does not describe.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MisplacedPart {
    /// A view direction with an eye.
    View,
    /// An extent with an eye.
    Extent,
    /// A field of view without an eye.
    FovY,
}

impl std::fmt::Display for MisplacedPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MisplacedPart::View => {
                "view is for orthographic cameras: a pinhole camera (eye) looks at look_at"
            }
            MisplacedPart::Extent => {
                "extent is for orthographic cameras: a pinhole camera (eye) has fov_y"
            }
            MisplacedPart::FovY => "fov_y is for pinhole cameras: give eye too",
        })
    }
}

impl std::error::Error for MisplacedPart {}

impl CameraParts {
    /// The camera these parts describe over `grid`, or the part that does not fit it.
    pub fn camera(&self, grid: &SphericalGrid) -> Result<Camera, MisplacedPart> {
        let mut camera = match self.eye {
            Some(eye) => {
                if self.view.is_some() {
                    return Err(MisplacedPart::View);
                }
                if self.extent.is_some() {
                    return Err(MisplacedPart::Extent);
                }
                let camera = Camera::perspective(eye, self.look_at.unwrap_or(grid.center()));
                self.fov_y.map_or(camera, |radians| camera.fov_y(radians))
            }
            None => {
                if self.fov_y.is_some() {
                    return Err(MisplacedPart::FovY);
                }
                let camera = Camera::orthographic(self.view.unwrap_or(DVec3::Z));
                let camera = self.look_at.map_or(camera, |p| camera.look_at(p));
                self.extent.map_or(camera, |(w, h)| camera.extent(w, h))
            }
        };
        if let Some(up) = self.up {
            camera = camera.up(up);
        }
        if let Some((px, py)) = self.size {
            camera = camera.size(px, py);
        }
        Ok(camera)
    }
}

/// Image size when none is given.
const DEFAULT_SIZE: (usize, usize) = (512, 512);

/// A pinhole camera's vertical field of view when none is given: 30 degrees.
const DEFAULT_FOV_Y: f64 = std::f64::consts::PI / 6.0;

/// `up` and `view` closer to parallel than this (the sine of the angle between them)
/// give no image plane.
const PARALLEL: f64 = 1e-12;

impl Camera {
    /// An orthographic camera looking along `view` (need not be unit); up `(0, 1, 0)` (or
    /// `(1, 0, 0)` when that is parallel to the view), centred on the grid's centre, the
    /// grid's outer diameter wide and high, 512 x 512 pixels.
    pub fn orthographic(view: DVec3) -> Self {
        Camera {
            lens: Lens::Orthographic { extent: None },
            view,
            up: None,
            look_at: None,
            size: DEFAULT_SIZE,
        }
    }

    /// A pinhole camera at `eye` looking at `look_at`; up as for
    /// [`Camera::orthographic`], a vertical field of view of 30 degrees, 512 x 512 pixels.
    pub fn perspective(eye: DVec3, look_at: DVec3) -> Self {
        Camera {
            lens: Lens::Perspective {
                eye,
                fov_y: DEFAULT_FOV_Y,
            },
            view: look_at - eye,
            up: None,
            look_at: Some(look_at),
            size: DEFAULT_SIZE,
        }
    }

    /// The image's up direction (need not be unit nor perpendicular to the view, only not
    /// parallel to it).
    pub fn up(mut self, up: DVec3) -> Self {
        self.up = Some(up);
        self
    }

    /// The centre of an orthographic image plane's footprint (default: the grid's
    /// centre). A pinhole camera's view direction follows from it.
    pub fn look_at(mut self, point: DVec3) -> Self {
        self.look_at = Some(point);
        if let Lens::Perspective { eye, .. } = self.lens {
            self.view = point - eye;
        }
        self
    }

    /// The world width and height an orthographic image covers (default: the grid's
    /// outer diameter for both). No effect on a pinhole camera.
    pub fn extent(mut self, width: f64, height: f64) -> Self {
        if let Lens::Orthographic { extent } = &mut self.lens {
            *extent = Some((width, height));
        }
        self
    }

    /// A pinhole camera's vertical field of view, in radians, in `(0, pi)`. No effect on
    /// an orthographic camera.
    pub fn fov_y(mut self, radians: f64) -> Self {
        if let Lens::Perspective { fov_y, .. } = &mut self.lens {
            *fov_y = radians;
        }
        self
    }

    /// The image size in pixels, `(PX, PY)`: columns, rows.
    pub fn size(mut self, px: usize, py: usize) -> Self {
        self.size = (px, py);
        self
    }

    /// The image size in pixels, `(PX, PY)`.
    pub fn pixels(&self) -> (usize, usize) {
        self.size
    }

    /// The ray pixel `(row, col)` sees over `grid`, exactly as a projection walks it: a
    /// unit direction, over all of the grid that lies on its line (orthographic) or ahead
    /// of the eye (perspective). For host renderers that walk the camera's rays
    /// themselves.
    pub fn ray(&self, grid: &SphericalGrid, row: usize, col: usize) -> Result<Ray, ProjectError> {
        Ok(self.lines(grid)?.ray(row, col))
    }

    /// The camera's lines for `grid`, or the reason it has none.
    pub(crate) fn lines(&self, grid: &SphericalGrid) -> Result<PixelLines, ProjectError> {
        let (px, py) = self.size;
        if px == 0 || py == 0 || px.checked_mul(py).is_none_or(|n| n > isize::MAX as usize) {
            return Err(ProjectError::Size { px, py });
        }
        let look_at = self.look_at.unwrap_or(grid.center());
        if !self.view.is_finite() || !look_at.is_finite() {
            return Err(ProjectError::NonFiniteCamera);
        }
        if self.view.length_squared() == 0.0 || !self.view.normalize().is_finite() {
            return Err(ProjectError::ZeroView);
        }
        let view = self.view.normalize();
        let up = match self.up {
            Some(up) if !up.is_finite() => return Err(ProjectError::NonFiniteCamera),
            Some(up) if !across(view, up) => return Err(ProjectError::UpParallelToView),
            Some(up) => up,
            None if across(view, DVec3::Y) => DVec3::Y,
            None => DVec3::X,
        };
        let right = view.cross(up.normalize()).normalize();
        let up = right.cross(view);
        let (w, h, origin) = match self.lens {
            Lens::Orthographic { extent } => {
                let diameter = 2.0 * grid.r_max();
                let (w, h) = extent.unwrap_or((diameter, diameter));
                if !(w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite()) {
                    return Err(ProjectError::Extent {
                        width: w,
                        height: h,
                    });
                }
                (w, h, Origin::Plane { look_at })
            }
            Lens::Perspective { eye, fov_y } => {
                if !eye.is_finite() {
                    return Err(ProjectError::NonFiniteCamera);
                }
                if !(fov_y > 0.0 && fov_y < std::f64::consts::PI) {
                    return Err(ProjectError::FieldOfView(fov_y));
                }
                let h = 2.0 * (fov_y / 2.0).tan();
                (h * px as f64 / py as f64, h, Origin::Eye { eye })
            }
        };
        Ok(PixelLines {
            origin,
            view,
            right,
            up,
            pixel: (w / px as f64, h / py as f64),
            size: (px, py),
            center: grid.center(),
            reach: 2.0 * grid.r_max(),
        })
    }
}

/// Whether `up` is far enough from parallel to `view` (unit) to span an image plane.
fn across(view: DVec3, up: DVec3) -> bool {
    let up = up.normalize();
    up.is_finite() && view.cross(up).length() > PARALLEL
}

/// Where a camera's lines start.
#[derive(Clone, Copy, Debug)]
enum Origin {
    /// Through the image plane around `look_at`, each line from before the grid on.
    Plane { look_at: DVec3 },
    /// From the eye.
    Eye { eye: DVec3 },
}

/// A checked camera's lines, one per pixel.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PixelLines {
    origin: Origin,
    /// Unit vectors: the view, and the image plane's right and up.
    view: DVec3,
    right: DVec3,
    up: DVec3,
    /// The image plane's pixel width and height.
    pixel: (f64, f64),
    size: (usize, usize),
    center: DVec3,
    /// More than the distance across the grid.
    reach: f64,
}

impl PixelLines {
    /// `(PX, PY)`.
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// Whether the lines are an orthographic camera's centred on the grid's centre: then
    /// the line of pixel `(PY - 1 - row, PX - 1 - col)` is that of `(row, col)` mirrored
    /// through the centre (to rounding).
    pub fn centred(&self) -> bool {
        matches!(self.origin, Origin::Plane { look_at } if look_at == self.center)
    }

    /// The lines' common unit direction, for an orthographic camera; `None` for a pinhole
    /// camera.
    pub fn parallel(&self) -> Option<DVec3> {
        match self.origin {
            Origin::Plane { .. } => Some(self.view),
            Origin::Eye { .. } => None,
        }
    }

    /// A pinhole camera's eye; `None` for an orthographic camera.
    pub fn eye(&self) -> Option<DVec3> {
        match self.origin {
            Origin::Plane { .. } => None,
            Origin::Eye { eye } => Some(eye),
        }
    }

    /// The unit view direction (the image centre's, for a pinhole camera).
    pub fn view(&self) -> DVec3 {
        self.view
    }

    /// The ray pixel `(row, col)` sees: a unit direction, walked over all of the grid that
    /// lies on its line (orthographic) or ahead of the eye (perspective).
    #[inline]
    pub fn ray(&self, row: usize, col: usize) -> Ray {
        let (px, py) = (self.size.0 as f64, self.size.1 as f64);
        let x = (col as f64 + 0.5 - px / 2.0) * self.pixel.0;
        let y = (py / 2.0 - row as f64 - 0.5) * self.pixel.1;
        match self.origin {
            Origin::Plane { look_at } => {
                let o = look_at + x * self.right + y * self.up;
                // The line comes closest to the centre at `s`; every point of the grid
                // on it lies within `r_max` of that.
                let s = (self.center - o).dot(self.view);
                Ray::with_range(o, self.view, s - self.reach, f64::INFINITY)
            }
            Origin::Eye { eye } => {
                let d = (self.view + x * self.right + y * self.up).normalize();
                Ray::new(eye, d)
            }
        }
    }
}
