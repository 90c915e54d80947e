use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use motionsmith::api::health::Health;

use crate::helpers::{app, get, send};

#[tokio::test]
async fn healthz_answers_ok_with_the_crate_version() {
    let answer = get(&app(), "/healthz").await;
    assert_eq!(answer.status, StatusCode::OK);
    let health: Health = answer.json();
    assert_eq!(health.status, "ok");
    assert_eq!(health.version, env!("CARGO_PKG_VERSION"));
}

#[tokio::test]
async fn readyz_answers_ready_before_shutdown() {
    let answer = get(&app(), "/readyz").await;
    assert_eq!(answer.status, StatusCode::OK);
    assert_eq!(answer.json::<Health>().status, "ready");
}

#[tokio::test]
async fn every_answer_carries_a_request_id_and_a_given_one_is_kept() {
    let app = app();
    let first = get(&app, "/healthz").await;
    let second = get(&app, "/healthz").await;
    let id = |a: &crate::helpers::Answer| {
        a.headers
            .get("x-request-id")
            .expect("x-request-id is set")
            .to_str()
            .unwrap()
            .to_string()
    };
    assert_eq!(id(&first).len(), 36, "a UUID");
    assert_ne!(id(&first), id(&second));

    let request = Request::get("/healthz")
        .header("x-request-id", "client-chosen-42")
        .body(Body::empty())
        .unwrap();
    let answer = send(&app, request).await;
    assert_eq!(id(&answer), "client-chosen-42");
}

#[tokio::test]
async fn an_unknown_route_is_a_404_problem() {
    let answer = get(&app(), "/v1/no-such-thing").await;
    assert_eq!(answer.status, StatusCode::NOT_FOUND);
    assert_eq!(answer.problem().type_, "/problems/not-found");
}

#[tokio::test]
async fn a_wrong_method_is_a_405_problem_that_names_the_allowed_one() {
    let answer = get(&app(), "/v1/inspect").await;
    assert_eq!(answer.status, StatusCode::METHOD_NOT_ALLOWED);
    answer.problem();
    let allow = answer.headers.get(header::ALLOW).expect("Allow header");
    assert!(allow.to_str().unwrap().contains("POST"));
}

#[tokio::test]
async fn openapi_json_is_served_and_equals_the_generated_document() {
    let answer = get(&app(), "/openapi.json").await;
    assert_eq!(answer.status, StatusCode::OK);
    let served: serde_json::Value = answer.json();
    let generated = serde_json::to_value(motionsmith::api::openapi()).unwrap();
    assert_eq!(served, generated);
}

#[tokio::test]
async fn the_docs_page_and_its_scripts_are_served_from_the_binary() {
    let app = app();
    let redirect = get(&app, "/docs").await;
    assert!(redirect.status.is_redirection());

    let page = get(&app, "/docs/").await;
    assert_eq!(page.status, StatusCode::OK);
    let html = page.text();
    assert!(html.contains("swagger-ui"), "{html}");
    // Every script and stylesheet the page names is a relative path.
    for attr in ["src=\"", "href=\""] {
        for piece in html.split(attr).skip(1) {
            let url = piece.split('"').next().unwrap();
            assert!(
                !url.contains("://"),
                "the docs page loads {url} from elsewhere"
            );
            if let Some(file) = url.strip_prefix("./") {
                let asset = get(&app, &format!("/docs/{file}")).await;
                assert_eq!(asset.status, StatusCode::OK, "{url}");
                assert!(!asset.body.is_empty());
            }
        }
    }
    let init = get(&app, "/docs/swagger-initializer.js").await;
    assert_eq!(init.status, StatusCode::OK);
    assert!(init.text().contains("/openapi.json"));
}
