//! Which adapter a renderer opens: every adapter wgpu finds ([`list`]), one chosen by name or
//! index and API ([`AdapterChoice`]), and the warning when the Vulkan loader finds none and
//! wgpu falls back to another API (a broken `VK_ICD_FILENAMES` ran on OpenGL and exited 0:
//! for driver CI a green run that tested nothing).

use crate::{Error, Result};

/// The adapter to open. Empty: `WGPU_ADAPTER_NAME` and `WGPU_BACKEND` as wgpu reads them,
/// else the adapter wgpu prefers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AdapterChoice {
    /// An adapter's index in [`list`] (of the APIs `api` allows), or a piece of its name
    /// (case does not matter); None: `WGPU_ADAPTER_NAME`, or wgpu's choice.
    pub adapter: Option<String>,
    /// The APIs to look on, with the words that named them (`--api gl`); None:
    /// `WGPU_BACKEND`, or every API.
    pub api: Option<(wgpu::Backends, String)>,
}

/// One adapter wgpu found.
#[derive(Clone, Debug)]
pub struct AdapterEntry {
    /// Its index in the list (what `--adapter INDEX` takes).
    pub index: usize,
    /// Name, API, device type, driver.
    pub info: wgpu::AdapterInfo,
    /// Whether it has ray queries (the hardware traversal).
    pub ray_queries: bool,
}

/// The API's name as users write it: Vulkan, GL, Metal, DX12.
pub fn api_name(b: wgpu::Backend) -> &'static str {
    match b {
        wgpu::Backend::Vulkan => "Vulkan",
        wgpu::Backend::Gl => "GL",
        wgpu::Backend::Metal => "Metal",
        wgpu::Backend::Dx12 => "DX12",
        wgpu::Backend::BrowserWebGpu => "WebGPU",
        wgpu::Backend::Noop => "Noop",
    }
}

/// The device type in words: cpu, integrated, discrete, virtual, other.
pub fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::IntegratedGpu => "integrated",
        wgpu::DeviceType::DiscreteGpu => "discrete",
        wgpu::DeviceType::VirtualGpu => "virtual",
        wgpu::DeviceType::Other => "other",
    }
}

/// The APIs a `--api` value names (`vulkan`, `gl`, `metal`, `dx12`, or several with commas),
/// or an error naming those there are.
pub fn parse_api(words: &str) -> std::result::Result<wgpu::Backends, String> {
    let mut b = wgpu::Backends::empty();
    for w in words.split(',') {
        b |= match w.trim().to_lowercase().as_str() {
            "vulkan" | "vk" => wgpu::Backends::VULKAN,
            "gl" | "gles" | "opengl" => wgpu::Backends::GL,
            "metal" | "mtl" => wgpu::Backends::METAL,
            "dx12" | "d3d12" => wgpu::Backends::DX12,
            other => {
                return Err(format!(
                    "unknown API `{}` (vulkan, gl, metal or dx12; several with commas)",
                    crate::escape(other, 40)
                ));
            }
        };
    }
    Ok(b)
}

/// The APIs to look on: the choice's, else `WGPU_BACKEND`'s, else all; and whether they were
/// named (by the choice or the environment), with the words that named them.
fn apis(choice: &AdapterChoice) -> (wgpu::Backends, Option<String>) {
    if let Some((b, words)) = &choice.api {
        return (*b, Some(format!("--api {words}")));
    }
    match std::env::var("WGPU_BACKEND") {
        Ok(v) => (
            wgpu::Backends::from_comma_list(&v),
            Some(format!("WGPU_BACKEND={}", crate::escape(&v, 40))),
        ),
        Err(_) => (wgpu::Backends::all(), None),
    }
}

pub(super) fn instance(backends: wgpu::Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    wgpu::Instance::new(desc)
}

fn entries(adapters: &[wgpu::Adapter]) -> Vec<AdapterEntry> {
    adapters
        .iter()
        .enumerate()
        .map(|(index, a)| AdapterEntry {
            index,
            info: a.get_info(),
            ray_queries: a
                .features()
                .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY),
        })
        .collect()
}

/// Every adapter wgpu finds on the APIs `choice` allows (all, without one), in the order
/// `--adapter INDEX` counts.
pub fn list(choice: &AdapterChoice) -> Vec<AdapterEntry> {
    let (backends, _) = apis(choice);
    let inst = instance(backends);
    entries(&pollster::block_on(inst.enumerate_adapters(backends)))
}

/// One line of an adapter for a list: `0: llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, cpu`.
pub fn brief(e: &AdapterEntry) -> String {
    format!(
        "{}: {}, {}, {}",
        e.index,
        e.info.name,
        api_name(e.info.backend),
        device_type_name(e.info.device_type)
    )
}

const HOW: &str = "install a Vulkan driver (on Debian/Ubuntu without a GPU: \
                   `apt-get install mesa-vulkan-drivers` for the lavapipe software driver), \
                   or render on the CPU reference (`whitted render --backend cpu`)";

/// The adapter `choice` names, and the warning to print when it is a fall-back
/// from Vulkan that nobody asked for.
pub(super) async fn pick(choice: &AdapterChoice) -> Result<(wgpu::Adapter, Option<String>)> {
    let (backends, named) = apis(choice);
    let inst = instance(backends);
    let wanted = choice
        .adapter
        .clone()
        .map(|w| (w, "--adapter"))
        .or_else(|| {
            std::env::var("WGPU_ADAPTER_NAME")
                .ok()
                .map(|w| (w, "WGPU_ADAPTER_NAME"))
        });
    let adapter = if let Some(w) = wanted {
        named_adapter(&inst, backends, w, &named).await?
    } else {
        inst.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            compatible_surface: None,
            ..Default::default()
        })
        .await
        .map_err(|e| {
            let chosen = named
                .as_ref()
                .map(|n| format!(" with {n} (name another API, or leave it out)"))
                .unwrap_or_default();
            // A Vulkan driver named by the environment that loads nothing is the likelier
            // cause where one is named.
            let icd = std::env::var("VK_ICD_FILENAMES")
                .or_else(|_| std::env::var("VK_DRIVER_FILES"))
                .map(|p| {
                    format!(
                        " (VK_ICD_FILENAMES or VK_DRIVER_FILES names {})",
                        crate::escape(&p, 200)
                    )
                })
                .unwrap_or_default();
            Error::NoAdapter(format!("no GPU adapter found{chosen}{icd} ({e}); {HOW}"))
        })?
    };
    let warning = match named {
        None => fall_back_warning(&adapter.get_info()).await,
        Some(_) => None,
    };
    Ok((adapter, warning))
}

/// The adapter `wanted` names (an index or a piece of a name; `by` is what gave it), among
/// those of `backends`, or an error listing them.
async fn named_adapter(
    inst: &wgpu::Instance,
    backends: wgpu::Backends,
    (wanted, by): (String, &str),
    named: &Option<String>,
) -> Result<wgpu::Adapter> {
    let adapters = inst.enumerate_adapters(backends).await;
    let list = entries(&adapters);
    let found = match wanted.trim().parse::<usize>() {
        Ok(i) => i,
        Err(_) => {
            let w = wanted.to_lowercase();
            list.iter()
                .position(|e| e.info.name.to_lowercase().contains(&w))
                .unwrap_or(usize::MAX)
        }
    };
    let Some(adapter) = adapters.into_iter().nth(found) else {
        let there: Vec<String> = list.iter().map(brief).collect();
        return Err(Error::NoAdapter(format!(
            "{by} {}: {}{} (found: {})",
            crate::escape(&wanted, 80),
            if wanted.trim().parse::<usize>().is_ok() {
                "no adapter has that index"
            } else {
                "no adapter's name contains it"
            },
            named
                .as_ref()
                .map(|n| format!(" with {n}"))
                .unwrap_or_default(),
            if there.is_empty() {
                "none".to_string()
            } else {
                there.join("; ")
            }
        )));
    };
    Ok(adapter)
}

/// The warning when wgpu chose `info`, a GL adapter nobody named, because the Vulkan loader
/// found no driver: what it found and why.
async fn fall_back_warning(info: &wgpu::AdapterInfo) -> Option<String> {
    if info.backend != wgpu::Backend::Gl {
        return None;
    }
    let vulkan = instance(wgpu::Backends::VULKAN)
        .enumerate_adapters(wgpu::Backends::VULKAN)
        .await;
    let why = match std::env::var("VK_ICD_FILENAMES").or_else(|_| std::env::var("VK_DRIVER_FILES"))
    {
        Ok(icd) => format!(
            "the Vulkan loader found no driver where VK_ICD_FILENAMES or VK_DRIVER_FILES \
             points ({})",
            crate::escape(&icd, 200)
        ),
        Err(_) => "the Vulkan loader found no driver".to_string(),
    };
    vulkan.is_empty().then(|| {
        format!(
            "warning: no Vulkan adapter: {why}; running on {} ({}) instead. Pass --api gl to \
             choose it (and not be warned), or fix the Vulkan driver",
            api_name(info.backend),
            info.name
        )
    })
}
