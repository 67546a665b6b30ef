//! The exit codes of the `imsynth` command line (DESIGN §8) and the mapping from the scene
//! library's errors to them.

use imsynth_scene::{Error, ImageIoError, ObjError};
use imsynth_vk::VkError;

/// The CLI's exit codes (DESIGN §8; the numbers are BSD `sysexits.h`'s where one fits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ExitStatus {
    /// 0: success.
    Ok,
    /// 1: a comparison failed (a difference over its threshold).
    ComparisonFailed,
    /// 2: bad command line.
    Usage,
    /// 65 (`EX_DATAERR`): bad input data: scene, OBJ, texture or EXR content, or a request
    /// larger than the device allows.
    DataError,
    /// 69 (`EX_UNAVAILABLE`): no Vulkan loader or device, or a missing device feature.
    Unavailable,
    /// 70 (`EX_SOFTWARE`): internal error.
    Internal,
    /// 74 (`EX_IOERR`): reading or writing a file failed.
    Io,
    /// 75 (`EX_TEMPFAIL`): GPU timeout or device lost.
    TempFail,
}

impl ExitStatus {
    /// The process exit code.
    #[must_use]
    pub const fn code(self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::ComparisonFailed => 1,
            Self::Usage => 2,
            Self::DataError => 65,
            Self::Unavailable => 69,
            Self::Internal => 70,
            Self::Io => 74,
            Self::TempFail => 75,
        }
    }
}

/// The exit code of a library error (DESIGN §8).
#[must_use]
pub fn exit_status(error: &Error) -> ExitStatus {
    match error {
        Error::Request(_) => ExitStatus::Usage,
        Error::File(_) => ExitStatus::Io,
        Error::Scene(_)
        | Error::Render(_)
        | Error::Deform { .. }
        | Error::Lines(_)
        | Error::Memory(_) => ExitStatus::DataError,
        Error::Image(e) => match e {
            ImageIoError::File(_) => ExitStatus::Io,
            ImageIoError::Invalid { .. } => ExitStatus::DataError,
            ImageIoError::Encode { .. } => ExitStatus::Internal,
        },
        Error::Obj(ObjError::Io(_)) => ExitStatus::Io,
        Error::Obj(_) => ExitStatus::DataError,
        Error::Vk(e) => vk_exit_status(e),
        Error::Dmc(e) => dmc_exit_status(e),
        Error::Internal(_) => ExitStatus::Internal,
    }
}

/// Exit code of a Data Matrix error: options out of range or text that cannot be encoded 2,
/// the renderer failing 70, anything the reader did not find or decode 65.
fn dmc_exit_status(e: &imsynth_kernel::dmc::DmcError) -> ExitStatus {
    use imsynth_kernel::dmc::DmcError as D;
    match e {
        D::EmptyText | D::TextTooLong { .. } | D::InvalidParameter { .. } => ExitStatus::Usage,
        D::Render(_) => ExitStatus::Internal,
        _ => ExitStatus::DataError,
    }
}

/// Exit code of a Vulkan-layer error: a bad `IMSYNTH_*` variable 2 (usage), no
/// loader/driver/device/feature 69 (including a failed call
/// whose result says so: no compatible driver, a missing layer, extension or feature), a
/// request over a device limit or an invalid scene 65 (bad input), timeout or device lost 75,
/// anything else 70.
fn vk_exit_status(e: &VkError) -> ExitStatus {
    use ash::vk::Result as R;
    match e {
        VkError::Config { .. } => ExitStatus::Usage,
        VkError::Loader(_)
        | VkError::NoDevice(_)
        | VkError::NoDriver { .. }
        | VkError::NoSurface(_)
        | VkError::MissingFeature { .. } => ExitStatus::Unavailable,
        VkError::Call {
            result:
                R::ERROR_INCOMPATIBLE_DRIVER
                | R::ERROR_LAYER_NOT_PRESENT
                | R::ERROR_EXTENSION_NOT_PRESENT
                | R::ERROR_FEATURE_NOT_PRESENT,
            ..
        } => ExitStatus::Unavailable,
        VkError::Limit { .. } | VkError::Scene(_) | VkError::Trace(_) => ExitStatus::DataError,
        VkError::Timeout { .. } | VkError::DeviceLost { .. } => ExitStatus::TempFail,
        VkError::Call { .. }
        | VkError::Allocation { .. }
        | VkError::Shader { .. }
        | VkError::BufferUse { .. } => ExitStatus::Internal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_that_cannot_present_is_one_line_and_69() {
        use imsynth_vk::present::{present_queue_family, PresentSupport};
        // No VK_KHR_swapchain; a compute queue family that cannot present.
        for (swapchain, presenting) in [(false, &[true][..]), (true, &[false, true][..])] {
            let support = PresentSupport {
                device: "d",
                swapchain,
                queue_family: 0,
                presenting,
            };
            let error = Error::Vk(present_queue_family(&support).unwrap_err());
            assert_eq!(exit_status(&error).code(), 69, "{error}");
            assert_eq!(error.to_string().lines().count(), 1, "{error}");
        }
    }

    #[test]
    fn vk_errors_map_to_design_exit_codes() {
        let code = |e: VkError| exit_status(&Error::Vk(e)).code();
        assert_eq!(code(VkError::Loader("x".into())), 69);
        assert_eq!(code(VkError::NoDevice("x".into())), 69);
        assert_eq!(code(VkError::NoSurface("x".into())), 69);
        assert_eq!(
            code(VkError::NoDriver {
                call: "vkCreateInstance",
                result: ash::vk::Result::ERROR_OUT_OF_HOST_MEMORY
            }),
            69
        );
        assert_eq!(
            code(VkError::Config {
                variable: "IMSYNTH_TIMEOUT_S",
                value: "1e30".into(),
                accepted: "a number".into()
            }),
            2
        );
        assert_eq!(
            code(VkError::MissingFeature {
                device: "d".into(),
                feature: "f"
            }),
            69
        );
        assert_eq!(
            code(VkError::Timeout {
                what: "w".into(),
                seconds: 1.0
            }),
            75
        );
        assert_eq!(
            code(VkError::DeviceLost {
                call: "vkQueueSubmit"
            }),
            75
        );
        let limit = VkError::Limit {
            what: "w".into(),
            value: 2,
            limit: 1,
            limit_name: "l",
        };
        assert_eq!(code(limit), 65);
        assert_eq!(
            code(VkError::Shader {
                name: "s".into(),
                reason: "r".into()
            }),
            70
        );
        let call = |result| VkError::Call {
            call: "vkCreateInstance",
            result,
        };
        assert_eq!(code(call(ash::vk::Result::ERROR_INCOMPATIBLE_DRIVER)), 69);
        assert_eq!(code(call(ash::vk::Result::ERROR_LAYER_NOT_PRESENT)), 69);
        assert_eq!(code(call(ash::vk::Result::ERROR_OUT_OF_HOST_MEMORY)), 70);
    }
}
