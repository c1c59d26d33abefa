//! Where the recording goes: a running viewer, a web viewer served from this process, or a file.

use std::path::PathBuf;

use rerun::RecordingStream;

/// One of the three sinks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// Stream to a running Rerun viewer over gRPC (`rerun` started separately); `None` uses the
    /// viewer's default URL `rerun+http://127.0.0.1:9876/proxy`.
    Connect {
        /// The viewer's gRPC URL.
        url: Option<String>,
    },
    /// Serve the web viewer from this process for remote inspection.
    ServeWeb(WebOptions),
    /// Write a headless `.rrd` file.
    Save {
        /// The file.
        path: PathBuf,
    },
}

/// Where the web viewer is served.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WebOptions {
    /// Address to bind, e.g. `127.0.0.1` (local only) or `0.0.0.0` (reachable from other
    /// machines). Default: `127.0.0.1`.
    pub bind_ip: String,
    /// Host name that browsers use to reach this machine, for the printed URL. Default:
    /// `localhost`.
    pub public_host: String,
    /// HTTP port of the viewer page. Default: 9090.
    pub web_port: u16,
    /// gRPC port the page reads the data from. Default: 9876.
    pub grpc_port: u16,
    /// History kept in memory for late-joining browsers, bytes. Default: 512 MiB.
    pub memory_limit_bytes: u64,
}

impl Default for WebOptions {
    fn default() -> Self {
        WebOptions {
            bind_ip: "127.0.0.1".into(),
            public_host: "localhost".into(),
            web_port: 9090,
            grpc_port: 9876,
            memory_limit_bytes: 512 << 20,
        }
    }
}

/// Why a sink could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// The recording stream could not be created.
    #[error("cannot open the rerun sink: {0}")]
    Recording(#[from] rerun::RecordingStreamError),
    /// The web viewer could not be served (e.g. its port is taken).
    #[error("cannot serve the web viewer on {bind_ip}:{port}: {reason}")]
    WebViewer {
        /// Address.
        bind_ip: String,
        /// Port.
        port: u16,
        /// What rerun said.
        reason: String,
    },
}

/// An open recording and what keeps its sink alive.
pub struct OpenRecording {
    /// The stream to log to.
    pub stream: RecordingStream,
    /// The URL to open in a browser, for the web sink.
    pub viewer_url: Option<String>,
    /// The web viewer's HTTP server (`re_web_viewer_server::WebViewerServer`); dropping it stops it.
    _web_server: Option<Box<dyn std::any::Any + Send>>,
}

/// The Rerun application id of foothold recordings.
pub const APP_ID: &str = "foothold";

/// Opens `sink`.
pub fn open(sink: &Sink) -> Result<OpenRecording, SinkError> {
    let builder = rerun::RecordingStreamBuilder::new(APP_ID);
    match sink {
        Sink::Save { path } => Ok(OpenRecording {
            stream: builder.save(path)?,
            viewer_url: None,
            _web_server: None,
        }),
        Sink::Connect { url } => {
            let stream = match url {
                Some(url) => builder.connect_grpc_opts(url.clone())?,
                None => builder.connect_grpc()?,
            };
            Ok(OpenRecording {
                stream,
                viewer_url: None,
                _web_server: None,
            })
        }
        Sink::ServeWeb(web) => {
            let options = rerun::ServerOptions {
                memory_limit: rerun::MemoryLimit::from_bytes(web.memory_limit_bytes),
                ..Default::default()
            };
            let stream = builder.serve_grpc_opts(&web.bind_ip, web.grpc_port, options)?;
            let grpc_url = format!("rerun+http://{}:{}/proxy", web.public_host, web.grpc_port);
            let server = rerun::serve_web_viewer(rerun::web_viewer::WebViewerConfig {
                bind_ip: web.bind_ip.clone(),
                web_port: web.web_port.into(),
                connect_to: vec![grpc_url.clone()],
                open_browser: false,
                ..Default::default()
            })
            .map_err(|err| SinkError::WebViewer {
                bind_ip: web.bind_ip.clone(),
                port: web.web_port,
                reason: err.to_string(),
            })?;
            let viewer_url = format!(
                "http://{}:{}/?url={}",
                web.public_host,
                web.web_port,
                grpc_url.replace('+', "%2B")
            );
            Ok(OpenRecording {
                stream,
                viewer_url: Some(viewer_url),
                _web_server: Some(Box::new(server)),
            })
        }
    }
}
